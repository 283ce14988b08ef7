// PickPlace and HandOver end to end on the default scene: the plan on the wire, the trace, the
// errors (unknown names, bad place, a failed task with its trace in error.data).
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "clients/client.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_fixture.h"

namespace imap {
namespace {

namespace pc = imap::protocol;
using Json = nlohmann::json;

using e2e::ErrorCode;

class TasksE2eTest : public e2e::ImapdSuite<TasksE2eTest> {
 protected:
  static void SetUpTestSuite() { StartImapd({"--workers", "2"}); }
  static Client Connect() { return ImapdSuite::Connect(std::chrono::seconds(300)); }
};

TEST_F(TasksE2eTest, PickPlaceTheGlassOntoTheKitchenTable) {
  Client c = Connect();
  const Json r = c.call("PickPlace", Json::parse(R"({"robot":"jido","object":"glass",
      "place":{"support":"kitchen_table"},"planner":"rrt_connect","seed":2,"time_limit":120})"));
  EXPECT_EQ(r["robot"], "jido");
  EXPECT_EQ(r["final_support"], "kitchen_table");
  EXPECT_GT(r["final_object_pose"]["position"][0].get<double>(), 5.0);
  const std::vector<std::string> kinds = {"transit", "approach", "lift", "transfer", "lower", "release", "retreat"};
  ASSERT_EQ(r["motions"].size(), 7u) << r["trace"];
  const std::size_t n = r["joint_names"].size();
  for (std::size_t i = 0; i < kinds.size(); ++i) {
    const Json& m = r["motions"][i];
    EXPECT_EQ(m["type"], kinds[i]);
    EXPECT_EQ(m["robot"], "jido");
    ASSERT_GE(m["waypoints"].size(), 2u);
    for (const Json& q : m["waypoints"]) EXPECT_EQ(q.size(), n);
    // Each motion starts where the previous one ended.
    if (i > 0) {
      EXPECT_EQ(m["waypoints"].front(), r["motions"][i - 1]["waypoints"].back());
    }
  }
  EXPECT_EQ(r["motions"][3]["object"], "glass");
  ASSERT_EQ(r["placements"].size(), 2u);
  EXPECT_EQ(r["placements"][0]["role"], "pick");
  EXPECT_EQ(r["placements"][1]["role"], "place");
  ASSERT_GE(r["grasps"].size(), 1u);
  EXPECT_TRUE(r["grasps"][0]["hand"].contains("gripper_joint"));
  // The trace names the controller's states, figure 2.3.
  ASSERT_GE(r["trace"].size(), 6u);
  EXPECT_EQ(r["trace"][0]["state"], "grasp_set");
  EXPECT_EQ(r["trace"][0]["operator"], "grasp_set");
  EXPECT_EQ(r["trace"][0]["flag"], "success");
  EXPECT_EQ(r["trace"].back()["state"], "release");
}

TEST_F(TasksE2eTest, PickPlaceErrorsNameTheField) {
  Client c = Connect();
  std::string msg;
  EXPECT_EQ(ErrorCode(c, "PickPlace", Json::parse(R"({"robot":"r2d2","object":"glass","place":{"support":"counter"}})"), &msg),
            pc::kNotFound);
  EXPECT_NE(msg.find("params.robot: no robot 'r2d2'"), std::string::npos) << msg;
  EXPECT_EQ(ErrorCode(c, "PickPlace", Json::parse(R"({"robot":"jido","object":"glass","place":{"support":"roof"}})"), &msg),
            pc::kNotFound);
  EXPECT_NE(msg.find("params.place.support: no support 'roof'"), std::string::npos) << msg;
  EXPECT_EQ(ErrorCode(c, "PickPlace", Json::parse(R"({"robot":"jido","object":"glass","place":{}})"), &msg),
            pc::kInvalidParams);
  EXPECT_NE(msg.find("params.place must have exactly one of"), std::string::npos) << msg;
  EXPECT_EQ(ErrorCode(c, "PickPlace", Json::parse(R"({"robot":"jido","object":"glass","place":{"support":"counter"},
      "planner":"astar"})"), &msg), pc::kInvalidParams);
  EXPECT_EQ(ErrorCode(c, "PickPlace", Json::parse(R"({"robot":"jido","object":"glass","place":{"support":"counter"},
      "time_limit":-1})"), &msg), pc::kInvalidParams);
  // A pose in the air is refused by the placement operator: the trace comes with the error.
  Json data;
  EXPECT_EQ(ErrorCode(c, "PickPlace", Json::parse(R"({"robot":"jido","object":"glass",
      "place":{"pose":{"position":[4,2,1.5]}}})"), &msg, &data), pc::kInvalidParams);
  EXPECT_NE(msg.find("does not rest on any support"), std::string::npos) << msg;
  EXPECT_EQ(data["failed_state"], "placements") << data;
  EXPECT_EQ(data["flag"], "invalid_input");
  EXPECT_EQ(data["trace"].size(), 2u) << data;
  // A tiny time limit: timed out, with the state that was stopped.
  EXPECT_EQ(ErrorCode(c, "PickPlace", Json::parse(R"({"robot":"jido","object":"glass","place":{"support":"counter"},
      "time_limit":0.0001})"), &msg, &data), pc::kTimedOut);
  EXPECT_EQ(data["flag"], "stopped");
  // The server keeps serving.
  EXPECT_EQ(c.call("Status", Json::object())["protocol"], "imap/1");
}

TEST_F(TasksE2eTest, HandOverTheGlassFromJidoToJido2) {
  Client c = Connect();
  const Json r = c.call("HandOver", Json::parse(R"({"giver":"jido","receiver":"jido2","object":"glass",
      "planner":"rrt_connect","seed":1,"time_limit":200})"));
  EXPECT_EQ(r["fallback"], false);
  ASSERT_TRUE(r["exchange"].is_object());
  EXPECT_TRUE(r["exchange"]["giver_configuration"].contains("base_x"));
  EXPECT_TRUE(r["exchange"]["receiver_configuration"].contains("base_x"));
  ASSERT_EQ(r["motions"].size(), 8u) << r["trace"];
  EXPECT_EQ(r["motions"][3]["type"], "transfer");
  EXPECT_EQ(r["motions"][3]["robot"], "jido");
  EXPECT_EQ(r["motions"][5]["type"], "approach");
  EXPECT_EQ(r["motions"][5]["robot"], "jido2");
  EXPECT_EQ(r["final_object_pose"], r["exchange"]["object_pose"]);
  EXPECT_EQ(r["trace"][0]["state"], "decomposition");
  EXPECT_EQ(r["trace"][1]["state"], "double_grasp");
  EXPECT_EQ(r["exchange_source"], "learnt");
  // The same hand-over again: the exchange configurations learnt by the first are reused.
  const Json again = c.call("HandOver", Json::parse(R"({"giver":"jido","receiver":"jido2","object":"glass",
      "planner":"rrt_connect","seed":1,"time_limit":200})"));
  EXPECT_EQ(again["exchange_source"], "cache");
  EXPECT_EQ(again["exchange"]["object_pose"], r["exchange"]["object_pose"]);
  std::string msg;
  EXPECT_EQ(ErrorCode(c, "HandOver", Json::parse(R"({"giver":"jido","receiver":"jido","object":"glass"})"), &msg),
            pc::kInvalidParams);
  EXPECT_NE(msg.find("different robots"), std::string::npos) << msg;
}

/// A 15 cm wide mug ("pot") on the living table, handle towards -x: too wide for jido's gripper
/// (0.1 m opening) across its body, graspable by its handle; removed again at the end.
class PotOnTheLivingTable {
 public:
  explicit PotOnTheLivingTable(Client& c) : c_(c) {
    c_.call("UpdateScene", Json::parse(R"({"edits":[{"op":"add_object","name":"pot",
        "object":{"shape":"mug","params":{"radius":0.075,"height":0.1}},
        "pose":{"position":[1.75,1.6,0.75],"orientation":{"x":0,"y":0,"z":0.7071068,"w":0.7071068}}}]})"));
  }
  ~PotOnTheLivingTable() { c_.call("UpdateScene", Json::parse(R"({"edits":[{"op":"remove_object","name":"pot"}]})")); }
  PotOnTheLivingTable(const PotOnTheLivingTable&) = delete;
  PotOnTheLivingTable& operator=(const PotOnTheLivingTable&) = delete;

 private:
  Client& c_;
};

TEST_F(TasksE2eTest, PickPlaceOfAWideMugFallsBackToTheNonConvexPlanner) {
  Client c = Connect();
  const PotOnTheLivingTable pot(c);
  const Json params = Json::parse(R"({"robot":"jido","object":"pot","planner":"rrt_connect","seed":1,"time_limit":120,
      "place":{"support":"living_table","region":[[1.1,2.0],[1.5,2.0],[1.5,2.3],[1.1,2.3]]}})");
  // The plain planner finds no grasp: the body is wider than the gripper opens.
  std::string msg;
  Json data;
  EXPECT_EQ(ErrorCode(c, "PickPlace", params, &msg, &data), pc::kPlanningFailed) << msg;
  EXPECT_EQ(data["failed_state"], "grasp_set") << data;
  // With a decomposition the grasp set comes from the non-convex planner, and the trace says so.
  Json with = params;
  with["decomposition"] = Json::parse(R"({"lambda":0.01})");
  const Json r = c.call("PickPlace", with);
  ASSERT_GE(r["trace"].size(), 6u);
  EXPECT_EQ(r["trace"][0]["state"], "grasp_set");
  EXPECT_EQ(r["trace"][0]["flag"], "success");
  const std::string reason = r["trace"][0]["reason"];
  EXPECT_EQ(reason.rfind("non-convex planner (iterative; ", 0), 0u) << reason;
  EXPECT_NE(reason.find("the plain planner found no grasp"), std::string::npos) << reason;
  EXPECT_EQ(r["trace"].back()["state"], "release");
  ASSERT_EQ(r["motions"].size(), 7u) << r["trace"];
  EXPECT_EQ(r["motions"][3]["object"], "pot");
  // It ends in the region, upright (its axis vertical) and resting on the table top (0.75 m).
  const Json& p = r["final_object_pose"];
  const double x = p["position"][0], y = p["position"][1], z = p["position"][2];
  EXPECT_GE(x, 1.1);
  EXPECT_LE(x, 1.5);
  EXPECT_GE(y, 2.0);
  EXPECT_LE(y, 2.3);
  EXPECT_NEAR(z, 0.75, 1e-6);
  const double qx = p["orientation"]["x"], qy = p["orientation"]["y"];
  EXPECT_NEAR(qx, 0.0, 1e-9);
  EXPECT_NEAR(qy, 0.0, 1e-9);
  EXPECT_EQ(r["final_support"], "living_table");
}

TEST_F(TasksE2eTest, DecompositionOfAPickPlaceOrHandOverIsStrictAndReachesTheTask) {
  Client c = Connect();
  std::string msg;
  EXPECT_EQ(ErrorCode(c, "PickPlace", Json::parse(R"({"robot":"jido","object":"glass","place":{"support":"counter"},
      "decomposition":{"stratgy":"complete"}})"), &msg), pc::kInvalidParams);
  EXPECT_NE(msg.find("params.decomposition.stratgy is not a member of params.decomposition; did you mean strategy?"),
            std::string::npos) << msg;
  EXPECT_EQ(ErrorCode(c, "HandOver", Json::parse(R"({"giver":"jido","receiver":"jido2","object":"glass",
      "decomposition":{"max_parts":0}})"), &msg), pc::kInvalidParams);
  EXPECT_NE(msg.find("params.decomposition.max_parts"), std::string::npos) << msg;
  // A decomposition into one part leaves no double grasp: the hand-over falls back to a
  // pick-and-place next to the receiver, whose trace names the planner of each grasp.
  const Json r = c.call("HandOver", Json::parse(R"({"giver":"jido","receiver":"jido2","object":"glass",
      "planner":"rrt_connect","seed":1,"time_limit":200,"decomposition":{"max_parts":1}})"));
  EXPECT_EQ(r["fallback"], true);
  EXPECT_NE(r["fallback_reason"].get<std::string>().find("does not decompose into two parts"), std::string::npos)
      << r["fallback_reason"];
  bool receiver = false, giver = false;
  for (const Json& e : r["trace"]) {
    if (e["state"] == "fallback_placement" && e["flag"] == "success") {
      EXPECT_EQ(e["reason"], "receiver's grasp: plain planner");
      receiver = true;
    }
    if (e["state"] == "pick_place/grasp_set") {
      EXPECT_EQ(e["reason"].get<std::string>().rfind("plain planner: ", 0), 0u) << e;
      giver = true;
    }
  }
  EXPECT_TRUE(receiver) << r["trace"];
  EXPECT_TRUE(giver) << r["trace"];
}

}  // namespace
}  // namespace imap
