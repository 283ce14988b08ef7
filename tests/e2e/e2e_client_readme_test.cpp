// End to end: every `imap` command of clients/README.md's examples runs against a live imapd
// (the bundled default scene) and exits 0, so the documented lines stay true.
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/e2e/imapd_fixture.h"
#include "tests/test_support.h"

namespace imap::e2e {
namespace {

/// The lines of the ```sh blocks of `path` that run `imap`.
std::vector<std::string> ShellExamples(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  bool in_block = false;
  for (std::string l; std::getline(in, l);) {
    if (l.rfind("```", 0) == 0) {
      in_block = l == "```sh";
      continue;
    }
    if (in_block && l.find("imap ") != std::string::npos) lines.push_back(l);
  }
  return lines;
}

TEST(ClientReadmeTest, EveryCliExampleOfTheClientsReadmeSucceeds) {
  const auto examples = ShellExamples(imap::testing::SourceDir() / "clients" / "README.md");
  ASSERT_GE(examples.size(), 8u) << "the examples block of clients/README.md was not found";
  ImapdProcess server({"--workers", "2"});
  const std::string imap = CliPath() + " --port " + std::to_string(server.port()) + " --no-progress";
  TempDir dir;
  for (const std::string& example : examples) {
    std::string command = example;
    for (std::size_t at = command.find("imap "); at != std::string::npos; at = command.find("imap ", at + imap.size()))
      command.replace(at, 4, imap);
    const CommandResult r = RunCommand("cd " + dir.path().string() + " && " + command + " 2>&1");
    EXPECT_EQ(r.exit_code, 0) << example << "\n" << r.out;
    EXPECT_FALSE(r.out.empty()) << example;
  }
  EXPECT_EQ(server.Stop(), 0);
}

}  // namespace
}  // namespace imap::e2e
