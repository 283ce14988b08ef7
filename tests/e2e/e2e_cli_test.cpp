// End to end through the `imap` command-line client.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "clients/client.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_fixture.h"

namespace imap::e2e {
namespace {

class CliTest : public ImapdSuite<CliTest> {
 protected:
  static void SetUpTestSuite() { StartImapd({"--workers", "2"}); }
  static std::string Imap(const std::string& args) {
    return CliPath() + " --port " + std::to_string(server_->port()) + " " + args;
  }
  static std::vector<Json> JsonLines(const std::string& out) {
    std::vector<Json> lines;
    std::istringstream in(out);
    std::string line;
    while (std::getline(in, line)) lines.push_back(Json::parse(line));
    return lines;
  }
};

TEST_F(CliTest, StatusHumanAndJson) {
  CommandResult r = RunCommand(Imap("status"));
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("imapd 0.1.0 (imap/1)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("scene: default"), std::string::npos) << r.out;
  r = RunCommand(Imap("--json status"));
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(Json::parse(r.out)["protocol"], "imap/1");
}

TEST_F(CliTest, InspectLocalFileShapeAndErrors) {
  TempDir dir;
  const auto file = dir.path() / "tet.obj";
  std::ofstream(file) << "v 0 0 0\nv 2 0 0\nv 0 2 0\nv 0 0 2\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  CommandResult r = RunCommand(Imap("--json inspect " + file.string()));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NEAR(Json::parse(r.out)["volume"].get<double>(), 8.0 / 6.0, 1e-12);
  r = RunCommand(Imap("inspect --shape box --params '{\"sx\":1,\"sy\":1,\"sz\":2}'"));
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("volume 2 m^3"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("closed true"), std::string::npos) << r.out;
  r = RunCommand(Imap("inspect --remote ../x.stl 2>&1"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("-32602"), std::string::npos) << r.out;
}

TEST_F(CliTest, CallPrintsRawResultOrTheErrorWithNonZeroExit) {
  CommandResult r = RunCommand(Imap("call Inspect '{\"object\":{\"shape\":\"cube\"}}'"));
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_NEAR(Json::parse(r.out)["volume"].get<double>(), 0.001, 1e-12);
  r = RunCommand("echo '{}' | " + Imap("call Status -"));
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(Json::parse(r.out)["protocol"], "imap/1");
  r = RunCommand(Imap("call PickAndPlace '{}' 2>&1"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("-32601"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("method not found: PickAndPlace"), std::string::npos) << r.out;
  r = RunCommand(CliPath() + " --port 1 --connect-timeout-ms 500 status 2>&1");
  EXPECT_EQ(r.exit_code, 3) << r.out;
}

TEST_F(CliTest, BatchKeepsInputOrderWithConcurrency) {
  TempDir dir;
  const auto file = dir.path() / "in.jsonl";
  {
    std::ofstream in(file);
    for (int i = 1; i <= 60; ++i) {
      if (i % 10 == 0) in << R"({"jsonrpc":"2.0","id":"s)" << i << R"(","method":"Status"})" << "\n";
      else in << R"({"object":{"shape":"cube","params":{"side":)" << i << "}}}\n";
    }
  }
  CommandResult r = RunCommand(Imap("batch " + file.string() + " --method Inspect --concurrency 8 --stats 2>" +
                                    (dir.path() / "err.txt").string()));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto lines = JsonLines(r.out);
  ASSERT_EQ(lines.size(), 60u);
  for (int i = 1; i <= 60; ++i) {
    const Json& l = lines[i - 1];
    if (i % 10 == 0) {
      std::string expected_id = "s";  // (not "s" + ...: GCC 12 -Wrestrict false positive)
      expected_id += std::to_string(i);
      EXPECT_EQ(l["id"], expected_id);
      EXPECT_EQ(l["result"]["protocol"], "imap/1");
    } else {
      EXPECT_EQ(l["id"], i);  // the line number
      EXPECT_NEAR(l["result"]["volume"].get<double>(), double(i) * i * i, 1e-9 * i * i * i);
    }
  }
  std::ifstream err(dir.path() / "err.txt");
  std::stringstream stats;
  stats << err.rdbuf();
  EXPECT_NE(stats.str().find("requests=60 errors=0"), std::string::npos) << stats.str();
  EXPECT_NE(stats.str().find("p99_ms="), std::string::npos);

  // A failing request is reported on its line, and the exit code says so.
  r = RunCommand("printf '%s\\n' '{\"object\":{}}' '{\"object\":{\"shape\":\"cube\"}}' | " +
                 Imap("batch --method Inspect 2>/dev/null"));
  EXPECT_EQ(r.exit_code, 1);
  const auto mixed = JsonLines(r.out);
  ASSERT_EQ(mixed.size(), 2u);
  EXPECT_EQ(mixed[0]["error"]["code"], imap::protocol::kInvalidParams);
  EXPECT_TRUE(mixed[1].contains("result"));
}

}  // namespace
}  // namespace imap::e2e
