// End to end through the `imap` command-line client.
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "clients/client.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_fixture.h"
#include "tests/test_support.h"

extern char** environ;

namespace imap::e2e {
namespace {

class CliTest : public ImapdSuite<CliTest> {
 protected:
  static void SetUpTestSuite() { StartImapd({"--workers", "2", "--max-timeout-ms", "3600000"}); }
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
  static std::string ReadFile(const std::filesystem::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }
};

// The tiny inline scene of PROTOCOL.md's LoadScene example.
constexpr const char* kTinyScene = R"({"name":"tiny","environment":[{"name":"floor","box":[2,2,0.02]}],"supports":[],
  "objects":[{"name":"cube","box":[0.1,0.1,0.1],"pose":{"xyz":[0,0,0.5]}}],"robots":[]})";

TEST_F(CliTest, VersionHelpAndUsageErrorsHaveTheDocumentedExitCodes) {
  CommandResult r = RunCommand(CliPath() + " --version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("imap 0.1.0 (protocol imap/1)"), std::string::npos) << r.out;
  r = RunCommand(CliPath() + " --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("pickplace"), std::string::npos) << r.out;
  EXPECT_EQ(RunCommand(CliPath() + " 2>/dev/null").exit_code, 2);                       // no subcommand
  EXPECT_EQ(RunCommand(CliPath() + " fly 2>/dev/null").exit_code, 2);                    // unknown subcommand
  EXPECT_EQ(RunCommand(Imap("status --frobnicate 2>/dev/null")).exit_code, 2);           // unknown option
  EXPECT_EQ(RunCommand(Imap("pickplace --robot jido 2>/dev/null")).exit_code, 2);        // required option missing
  EXPECT_EQ(RunCommand(Imap("plan --robot jido 2>/dev/null")).exit_code, 2);             // no goal
  EXPECT_EQ(RunCommand(Imap("plan --robot jido --goal '{x' 2>/dev/null")).exit_code, 2);  // not JSON
  EXPECT_EQ(RunCommand(Imap("load-scene /nonexistent.json 2>/dev/null")).exit_code, 2);
  EXPECT_EQ(RunCommand(Imap("--port notaport status 2>/dev/null")).exit_code, 2);
}

TEST_F(CliTest, EverySubcommandExitsThreeWhenItCannotConnect) {
  TempDir dir;
  std::ofstream(dir.path() / "x.json") << "[]";
  const std::string file = (dir.path() / "x.json").string();
  const std::vector<std::string> commands = {
      "status", "scenes", std::string("load-scene ") + file, std::string("update-scene ") + file,
      "inspect --shape cube", "grasp --shape cube", "decompose --shape cube", "plan --robot jido --goal {}",
      "pickplace --robot jido --object glass --place t", "handover --giver a --receiver b --object c", "cancel 1",
      "call Status", std::string("batch ") + file + " --method Status"};
  for (const std::string& args : commands) {
    if (args.rfind("batch", 0) == 0) std::ofstream(file) << "{}\n";
    const CommandResult r = RunCommand(CliPath() + " --port 1 --connect-timeout-ms 500 " + args + " 2>&1");
    EXPECT_EQ(r.exit_code, 3) << args << ": " << r.out;
  }
}

TEST_F(CliTest, JsonIsAcceptedAnywhereOnTheLine) {
  for (const char* args : {"--json status", "status --json", "--json scenes", "scenes --json"}) {
    const CommandResult r = RunCommand(Imap(args));
    ASSERT_EQ(r.exit_code, 0) << args;
    const Json j = Json::parse(r.out, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << args << ": " << r.out;
    EXPECT_TRUE(j.contains("protocol") || j["active"] == "default") << args << ": " << r.out;
  }
  // Connection options after the subcommand too.
  const CommandResult r = RunCommand(CliPath() + " status --json --port " + std::to_string(server_->port()));
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(Json::parse(r.out)["protocol"], "imap/1");
}

TEST_F(CliTest, ScenesLoadSceneUpdateSceneRoundTrip) {
  CommandResult r = RunCommand(Imap("scenes"));
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("active: default"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("kitchen_table"), std::string::npos) << r.out;

  TempDir dir;
  std::ofstream(dir.path() / "tiny.json") << kTinyScene;
  r = RunCommand(Imap("load-scene " + (dir.path() / "tiny.json").string()));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("scene tiny loaded from <request>, version 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("warning (object_off_support)"), std::string::npos) << r.out;
  // Again from stdin: the name is loaded, so it needs --replace.
  r = RunCommand("cat " + (dir.path() / "tiny.json").string() + " | " + Imap("load-scene - 2>&1"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("-32602"), std::string::npos) << r.out;
  r = RunCommand("cat " + (dir.path() / "tiny.json").string() + " | " + Imap("load-scene - --replace --json"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(Json::parse(r.out)["version"], 2);

  std::ofstream(dir.path() / "edits.json") << R"([{"op":"move_object","name":"cube","pose":{"position":[0,0,0.06]}}])";
  r = RunCommand(Imap("update-scene " + (dir.path() / "edits.json").string() + " --if-version 2"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("scene tiny at version 3"), std::string::npos) << r.out;
  r = RunCommand("cat " + (dir.path() / "edits.json").string() + " | " + Imap("update-scene - --if-version 2 2>&1"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("-32014"), std::string::npos) << r.out;

  r = RunCommand(Imap("call UnloadScene '{\"name\":\"tiny\"}' --json"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(Json::parse(r.out)["active"], "default");
}

TEST_F(CliTest, GraspPrintsATableOfGraspsWithQuality) {
  CommandResult r = RunCommand(Imap("grasp --shape box --params '{\"sx\":0.05,\"sy\":0.05,\"sz\":0.1}' --max-grasps 3"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("3 grasps (gripper3)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("epsilon"), std::string::npos) << r.out;
  std::size_t rows = 0;
  std::istringstream lines(r.out);
  for (std::string l; std::getline(lines, l);) rows += l.rfind("  0 ", 0) == 0 || l.rfind("  1 ", 0) == 0 || l.rfind("  2 ", 0) == 0;
  EXPECT_EQ(rows, 3u) << r.out;
  r = RunCommand(Imap("grasp --json --shape box --params '{\"sx\":0.05,\"sy\":0.05,\"sz\":0.1}' --max-grasps 3"));
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(Json::parse(r.out)["grasps"].size(), 3u);
}

TEST_F(CliTest, DecomposeSummarisesAndWritesPartFiles) {
  TempDir dir;
  const std::string torus = "--shape torus --params '{\"major_segments\":24,\"minor_segments\":12}'";
  CommandResult r = RunCommand(Imap("decompose " + torus + " --method acd --lambda 0.02 --out " +
                                    (dir.path() / "parts").string() + " 2>/dev/null"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("parts (acd, "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("concavity [m]"), std::string::npos) << r.out;
  std::size_t files = 0;
  for (const auto& f : std::filesystem::directory_iterator(dir.path() / "parts")) {
    EXPECT_EQ(f.path().extension(), ".obj");
    EXPECT_NE(ReadFile(f.path()).find("\nf "), std::string::npos) << f.path();
    ++files;
  }
  r = RunCommand(Imap("decompose --json " + torus + " --method acd --lambda 0.02"));
  ASSERT_EQ(r.exit_code, 0);
  const std::size_t parts = Json::parse(r.out)["parts"].size();
  EXPECT_GT(parts, 1u);
  EXPECT_EQ(files, parts);
  r = RunCommand(Imap("decompose " + torus + " --method iad --glb " + (dir.path() / "all.glb").string() + " 2>&1"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(ReadFile(dir.path() / "all.glb").substr(0, 4), "glTF");
  EXPECT_EQ(RunCommand(Imap("decompose " + torus + " --method voronoi 2>/dev/null")).exit_code, 1);
}

TEST_F(CliTest, PlanPrintsThePathAndGoesToAGrasp) {
  CommandResult r = RunCommand(Imap("plan --robot jido --goal '{\"base_x\":6.0,\"base_y\":1.5}' --planner rrt_connect --seed 3"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("path for jido: "), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("base_x"), std::string::npos) << r.out;
  r = RunCommand(Imap("plan --json --robot jido --grasp-of glass --planner rrt_connect --seed 1 --time-limit 60"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const Json j = Json::parse(r.out);
  EXPECT_GE(j["waypoints"].size(), 2u);
  EXPECT_EQ(j["robot"], "jido");
  r = RunCommand(Imap("plan --robot r2d2 --goal '{}' 2>&1"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("-32007"), std::string::npos) << r.out;
}

TEST_F(CliTest, PickPlaceAndHandOverPrintMotionsAndTrace) {
  CommandResult r = RunCommand(Imap("pickplace --robot jido --object glass --place kitchen_table --planner rrt_connect "
                                    "--seed 2 --time-limit 120"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("jido moves glass onto kitchen_table"), std::string::npos) << r.out;
  for (const char* word : {"motions:", "transit", "transfer", "retreat", "trace:", "grasp_set", "duration [ms]"})
    EXPECT_NE(r.out.find(word), std::string::npos) << word << " in " << r.out;
  // Exactly at a pose on a support, and a pose resting on nothing (refused, the code printed).
  r = RunCommand(Imap("pickplace --robot jido --object glass --pose '{\"position\":[6.0,1.4,0.75]}' "
                      "--support kitchen_table --planner rrt_connect --seed 2 --time-limit 120 --json"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NEAR(Json::parse(r.out)["final_object_pose"]["position"][0].get<double>(), 6.0, 1e-9);
  r = RunCommand(Imap("pickplace --robot jido --object glass --pose '{\"position\":[0,0,5]}' 2>&1"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("imap: error -32602 (invalid_params): placements: "), std::string::npos) << r.out;
  r = RunCommand(Imap("handover --giver jido --receiver jido2 --object glass --planner rrt_connect --seed 1 "
                      "--time-limit 200 --json"));
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const Json j = Json::parse(r.out);
  EXPECT_EQ(j["giver"], "jido");
  EXPECT_GE(j["motions"].size(), 2u);
  EXPECT_GE(j["trace"].size(), 2u);
  r = RunCommand(Imap("handover --giver jido --receiver jido --object glass 2>&1"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("-32602"), std::string::npos) << r.out;
}

TEST_F(CliTest, CancelOfARequestNotInFlightIsNotFound) {
  const CommandResult r = RunCommand(Imap("cancel 5 2>&1"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.out.find("-32007"), std::string::npos) << r.out;
}

// Ctrl-C: the CLI sends Cancel on its connection and exits 130 once the server answered.
TEST_F(CliTest, SigintCancelsALongDecomposeWithin200Ms) {
  TempDir dir;
  const std::string err = (dir.path() / "err.txt").string();
  const std::string port = std::to_string(server_->port());
  std::vector<std::string> args = {CliPath(), "--port", port, "--timeout-ms", "3600000", "--progress", "decompose",
                                   "--shape", "torus", "--params", R"({"major_segments":128,"minor_segments":64})",
                                   "--method", "acd", "--lambda", "1e-6", "--max-parts", "4096"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  // Running once the first progress report is drawn.
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (ReadFile(err).find('%') == std::string::npos && std::chrono::steady_clock::now() < until)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  ASSERT_NE(ReadFile(err).find('%'), std::string::npos) << "no progress bar: " << ReadFile(err);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_TRUE(WIFEXITED(status)) << "killed by the signal instead of cancelling";
  EXPECT_EQ(WEXITSTATUS(status), 130);
  EXPECT_LT(ms, 200.0 * imap::testing::kTimeScale);
  const std::string text = ReadFile(err);
  EXPECT_NE(text.find("cancelled (-32005 cancelled)"), std::string::npos) << text;
}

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
