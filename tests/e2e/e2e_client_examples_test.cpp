// End to end: the programs of clients/examples/ run against a live imapd (built in the tree;
// tests/e2e/find_package_test.sh builds them against the installed package).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/e2e/imapd_fixture.h"

namespace imap::e2e {
namespace {

std::string Example(const std::string& name) { return std::string(IMAP_E2E_EXAMPLES_DIR) + "/" + name; }

std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

std::vector<std::string> Split(const std::string& row) {
  std::vector<std::string> cells;
  std::stringstream s(row);
  for (std::string c; std::getline(s, c, ',');) cells.push_back(c);
  if (!row.empty() && row.back() == ',') cells.emplace_back();
  return cells;
}

/// An axis-aligned box mesh of sides sx, sy, sz [m] centred at the origin, as OBJ text.
std::string BoxObj(double sx, double sy, double sz) {
  std::ostringstream o;
  for (int i = 0; i < 8; ++i)
    o << "v " << ((i & 1) ? sx / 2 : -sx / 2) << " " << ((i & 2) ? sy / 2 : -sy / 2) << " "
      << ((i & 4) ? sz / 2 : -sz / 2) << "\n";
  // Outward faces (1-based vertex indices).
  o << "f 1 3 4\nf 1 4 2\nf 5 6 8\nf 5 8 7\nf 1 2 6\nf 1 6 5\nf 3 7 8\nf 3 8 4\nf 1 5 7\nf 1 7 3\nf 2 4 8\nf 2 8 6\n";
  return o.str();
}

class ClientExamplesTest : public ImapdSuite<ClientExamplesTest> {
 protected:
  static void SetUpTestSuite() { StartImapd({"--workers", "2", "--max-timeout-ms", "3600000"}); }
  static std::string Where() { return " 127.0.0.1 " + std::to_string(server_->port()); }
};

TEST_F(ClientExamplesTest, DemoPrintsStatusAndTheMug) {
  const CommandResult r = RunCommand(Example("imap_demo") + Where());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_NE(r.out.find("connected to imapd 0.1.0 (imap/1)"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("closed 1, genus 1"), std::string::npos) << r.out;
}

TEST_F(ClientExamplesTest, GraspSweepWritesOneCsvRowPerMesh) {
  TempDir dir;
  std::ofstream(dir.path() / "a_small.obj") << BoxObj(0.04, 0.04, 0.08);
  std::ofstream(dir.path() / "b_large.obj") << BoxObj(0.06, 0.05, 0.12);
  std::ofstream(dir.path() / "c_broken.obj") << "this is not a mesh\n";
  std::ofstream(dir.path() / "notes.txt") << "skipped\n";
  const CommandResult r = RunCommand(Example("imap_grasp_sweep") + " " + dir.path().string() + Where());
  EXPECT_EQ(r.exit_code, 1) << r.out;  // the broken file was refused
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 4u) << r.out;
  EXPECT_EQ(lines[0], "file,grasps,best_epsilon,best_total,elapsed_ms,error");
  for (int i : {1, 2}) {
    const auto cells = Split(lines[i]);
    ASSERT_EQ(cells.size(), 6u) << lines[i];
    EXPECT_EQ(cells[0], i == 1 ? "a_small.obj" : "b_large.obj");
    EXPECT_EQ(cells[1], "3") << lines[i];
    EXPECT_GT(std::stod(cells[2]), 0.0) << lines[i];
    EXPECT_EQ(cells[5], "");
  }
  const auto broken = Split(lines[3]);
  ASSERT_EQ(broken.size(), 6u) << lines[3];
  EXPECT_EQ(broken[0], "c_broken.obj");
  EXPECT_EQ(broken[5], "-32012") << lines[3];  // io_error: the mesh cannot be parsed
}

TEST_F(ClientExamplesTest, DeadlineCancelsTheDecompositionFromAnotherThread) {
  const CommandResult r = RunCommand(Example("imap_deadline") + " 600" + Where());
  ASSERT_EQ(r.exit_code, 0) << r.out;
  EXPECT_EQ(r.out.rfind("progress analysing 0.000 ", 0), 0u) << r.out;  // the first report, sent at once
  const auto at = r.out.find("cancelled after ");
  ASSERT_NE(at, std::string::npos) << r.out;
  const int ms = std::stoi(r.out.substr(at + 16));
  EXPECT_GE(ms, 600);
  EXPECT_LT(ms, 600 + 1000);
}

// Last: it changes the scene (the glass moves and comes back, the robot ends elsewhere).
TEST_F(ClientExamplesTest, SupervisorRunsTasksEachFromTheLastOnesFinalWorld) {
  const CommandResult r = RunCommand(Example("imap_supervisor") + Where() + " 2>&1");
  ASSERT_EQ(r.exit_code, 0) << r.out;
  const auto lines = Lines(r.out);
  ASSERT_EQ(lines.size(), 2u) << r.out;
  EXPECT_EQ(lines[0].rfind("task 1: jido put glass on kitchen_table at (", 0), 0u) << lines[0];
  EXPECT_NE(lines[0].find("7 motions"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("scene version 2"), std::string::npos) << lines[0];
  EXPECT_EQ(lines[1].rfind("task 2: jido put glass on living_table at (", 0), 0u) << lines[1];
  EXPECT_NE(lines[1].find("scene version 3"), std::string::npos) << lines[1];
  // The server's scene has the glass where the last task put it.
  Client c = Connect();
  const Json status = c.call("Status");
  EXPECT_EQ(status["scene_version"], 3) << status.dump().substr(0, 300);
}

}  // namespace
}  // namespace imap::e2e
