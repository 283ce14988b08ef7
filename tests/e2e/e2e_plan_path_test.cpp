// PlanPath end to end: warm roadmaps built in the background, warm queries, fallbacks, errors.
#include <gtest/gtest.h>

#include <chrono>
#include <algorithm>
#include <filesystem>
#include <vector>
#include <string>
#include <thread>

#include "clients/client.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_fixture.h"

namespace imap {
namespace {

namespace pc = imap::protocol;
using Json = nlohmann::json;

using e2e::ErrorCode;

class PlanPathE2eTest : public e2e::ImapdSuite<PlanPathE2eTest> {
 protected:
  static void SetUpTestSuite() {
    cache_ = std::filesystem::temp_directory_path() / ("imap_e2e_roadmaps_" + std::to_string(getpid()));
    std::filesystem::remove_all(cache_);
    StartImapd({"--workers", "2", "--roadmap", "visibility_prm", "--cache-dir", cache_.string()});
  }
  static void TearDownTestSuite() {
    StopImapd();
    std::filesystem::remove_all(cache_);
  }
  /// Status's roadmaps once every one has finished (or after 120 s, a failure).
  static Json WaitForRoadmaps(Client& c) { return e2e::WaitForRoadmaps(c, std::chrono::seconds(120)); }
  static inline std::filesystem::path cache_;
};

TEST_F(PlanPathE2eTest, WarmRoadmapAnswersTransitQueriesWithExactEnds) {
  Client c = Connect();
  const Json roadmaps = WaitForRoadmaps(c);
  ASSERT_EQ(roadmaps.size(), 3u);
  for (const Json& r : roadmaps) {
    EXPECT_GT(r["nodes"].get<int>(), 0) << r;
    EXPECT_EQ(r["source"], "built");
  }
  // Cache files were written for the next start.
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(cache_ / "roadmaps")) files += e.is_regular_file();
  EXPECT_EQ(files, 3);

  const Json params = Json::parse(R"({"robot":"jido","goal":{"base_x":6.0,"base_y":1.5},"seed":3})");
  const Json first = c.call("PlanPath", params);
  const Json again = c.call("PlanPath", params);
  EXPECT_EQ(again["solved_by"], "roadmap");
  EXPECT_EQ(again["stats"]["roadmap"]["state"], "ready");
  // Start and goal exact; the goal's named entries as asked.
  const Json& names = again["joint_names"];
  const Json& last = again["waypoints"].back();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i] == "base_x") {
      EXPECT_EQ(last[i].get<double>(), 6.0);
    }
    if (names[i] == "base_y") {
      EXPECT_EQ(last[i].get<double>(), 1.5);
    }
  }
  EXPECT_GE(again["waypoints"].size(), 2u);
  EXPECT_GT(again["length"].get<double>(), 0.0);
  EXPECT_EQ(first["waypoints"].front(), again["waypoints"].front());
  // A single-query planner on request.
  const Json rrt = c.call("PlanPath", Json::parse(R"({"robot":"jido","goal":{"base_x":6.0,"base_y":1.5},
      "planner":"rrt_connect","seed":3})"));
  EXPECT_EQ(rrt["solved_by"], "rrt_connect");
  EXPECT_EQ(rrt["waypoints"].back(), again["waypoints"].back());
}

TEST_F(PlanPathE2eTest, TransferCarriesTheGraspedGlass) {
  Client c = Connect();
  WaitForRoadmaps(c);
  // Grasp the glass on the living-room table, then carry it: the base drives, the arm keeps it.
  const Json g = c.call("GraspPlan", Json::parse(R"({"object":{"scene_object":"glass"},"robot":"jido","max_grasps":1})"));
  const Json q = g["grasps"][0]["robot_configuration"];
  Json params = Json::parse(R"({"robot":"jido","attach":{"object":"glass"},"seed":1,"time_limit":20})");
  params["start"] = q;
  params["goal"] = {{"base_x", 5.5}, {"base_y", 1.6}};
  const Json r = c.call("PlanPath", params);
  EXPECT_EQ(r["attached"], "glass");
  ASSERT_GE(r["waypoints"].size(), 2u);
  // It starts exactly at the grasp, and the gripper (not planned) stays closed on the glass.
  const Json& names = r["joint_names"];
  for (std::size_t i = 0; i < names.size(); ++i) {
    EXPECT_EQ(r["waypoints"].front()[i].get<double>(), q[names[i].get<std::string>()].get<double>());
  }
  for (const Json& w : r["waypoints"]) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i] == "gripper_joint") {
        EXPECT_EQ(w[i].get<double>(), q["gripper_joint"].get<double>());
      }
    }
  }
}

TEST_F(PlanPathE2eTest, ARestartLoadsTheCacheAndRebuildsACorruptFile) {
  {
    Client c = Connect();
    WaitForRoadmaps(c);  // the suite's server wrote the cache
  }
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(cache_ / "roadmaps")) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 3u);
  // Truncate one file: it must be ignored (with a warning) and rebuilt, the others loaded.
  const auto size = std::filesystem::file_size(files[0]);
  std::filesystem::resize_file(files[0], size / 2);
  e2e::ImapdProcess second({"--roadmap", "visibility_prm", "--cache-dir", cache_.string()});
  Client c = e2e::Connect(second.port(), /*reply_timeout=*/std::chrono::milliseconds(0));
  const Json roadmaps = WaitForRoadmaps(c);
  int loaded = 0, rebuilt = 0;
  for (const Json& r : roadmaps) {
    if (r["source"] == "cache") ++loaded;
    if (r["source"] == "built") {
      ++rebuilt;
      EXPECT_NE(r["message"].get<std::string>().find("ignored"), std::string::npos) << r;
    }
  }
  EXPECT_EQ(loaded, 2);
  EXPECT_EQ(rebuilt, 1);
  EXPECT_EQ(std::filesystem::file_size(files[0]), size);  // rewritten whole
  EXPECT_EQ(second.Stop(), 0);
}

TEST_F(PlanPathE2eTest, BadRequestsAndImpossibleGoalsFailClearly) {
  Client c = Connect();
  std::string msg;
  EXPECT_EQ(ErrorCode(c, "PlanPath", Json::parse(R"({"robot":"r2d2","goal":{}})"), &msg), pc::kNotFound);
  EXPECT_NE(msg.find("r2d2"), std::string::npos) << msg;
  EXPECT_EQ(ErrorCode(c, "PlanPath", Json::parse(R"({"robot":"jido","goal":{"elbow_of_doom":1}})"), &msg), pc::kInvalidParams);
  EXPECT_NE(msg.find("elbow_of_doom"), std::string::npos) << msg;
  EXPECT_EQ(ErrorCode(c, "PlanPath", Json::parse(R"({"robot":"jido","goal":{"base_x":0},"planner":"a_star"})"), &msg),
            pc::kInvalidParams);
  EXPECT_EQ(ErrorCode(c, "PlanPath", Json::parse(R"({"robot":"jido"})"), &msg), pc::kInvalidParams);
  EXPECT_NE(msg.find("goal"), std::string::npos) << msg;
  // The base inside the living-room table, under the glass.
  EXPECT_EQ(ErrorCode(c, "PlanPath", Json::parse(R"({"robot":"jido","goal":{"base_x":1.3,"base_y":2.1},"planner":"rrt_connect",
      "time_limit":1})"), &msg),
            pc::kGoalInCollision)
      << msg;
  EXPECT_NO_THROW(c.call("Status", Json::object()));
}

}  // namespace
}  // namespace imap
