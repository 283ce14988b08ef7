// GraspPlan end to end: free-flying hand on a procedural box in a pose, and a scene robot.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <string>

#include "clients/client.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_fixture.h"

namespace imap {
namespace {

namespace pc = imap::protocol;
using Json = nlohmann::json;

using e2e::ErrorCode;

class GraspE2eTest : public e2e::ImapdSuite<GraspE2eTest> {
 protected:
  static void SetUpTestSuite() { StartImapd({"--workers", "2"}); }
};

TEST_F(GraspE2eTest, FreeHandOnAPosedBoxGivesWorldFrameContactsOnItsSurface) {
  Client c = Connect();
  const Json params = Json::parse(R"({"object":{"shape":"box","params":{"sx":0.05,"sy":0.07,"sz":0.12},
      "pose":{"position":[1.0,2.0,0.5]}},"end_effector":"gripper3","max_grasps":4,"seed":3})");
  const Json r = c.call("GraspPlan", params);
  ASSERT_EQ(r["grasps"].size(), 4u);
  EXPECT_EQ(r["friction"], 0.5);
  EXPECT_EQ(r["cone_edges"], 8);
  EXPECT_NEAR(r["object"]["center_of_mass"][0].get<double>(), 1.0, 1e-12);
  double last = 1e9;
  for (const Json& g : r["grasps"]) {
    const double total = g["quality"]["total"].get<double>();
    EXPECT_LE(total, last);
    last = total;
    EXPECT_GT(g["quality"]["epsilon"].get<double>(), 0.0);
    ASSERT_EQ(g["contacts"].size(), 3u);
    for (const Json& ct : g["contacts"]) {
      // On the box surface in the world: one coordinate at its half extent.
      const double x = std::abs(ct["point"][0].get<double>() - 1.0), y = std::abs(ct["point"][1].get<double>() - 2.0),
                   z = std::abs(ct["point"][2].get<double>() - 0.5);
      const double on = std::min({std::abs(x - 0.025), std::abs(y - 0.035), std::abs(z - 0.06)});
      EXPECT_LT(on, 1e-9);
      EXPECT_LE(x, 0.025 + 1e-9);
      EXPECT_LE(y, 0.035 + 1e-9);
      EXPECT_LE(z, 0.06 + 1e-9);
      double n2 = 0, dot = 0;
      for (int k = 0; k < 3; ++k) {
        n2 += std::pow(ct["normal"][k].get<double>(), 2);
        dot += ct["normal"][k].get<double>() * ct["tangent"][k].get<double>();
      }
      EXPECT_NEAR(n2, 1.0, 1e-12);
      EXPECT_NEAR(dot, 0.0, 1e-12);
    }
    EXPECT_TRUE(g["hand_joints"].contains("opening"));
  }
  // Same request, same answer, bit for bit (results only; timings differ).
  Json again = c.call("GraspPlan", params);
  EXPECT_EQ(again["grasps"], r["grasps"]);
}

TEST_F(GraspE2eTest, SceneRobotGetsAFullConfigurationByJointName) {
  Client c = Connect();
  const Json r = c.call("GraspPlan", Json::parse(R"({"object":{"scene_object":"bottle"},"robot":"jido","max_grasps":1})"));
  ASSERT_EQ(r["grasps"].size(), 1u);
  const Json& q = r["grasps"][0]["robot_configuration"];
  for (const char* joint : {"arm_joint1", "arm_joint6", "gripper_joint"}) EXPECT_TRUE(q.contains(joint)) << joint;
  EXPECT_EQ(r["end_effector"], "gripper3");
  EXPECT_TRUE(r["stats"].contains("elapsed_ms"));
}

TEST_F(GraspE2eTest, LInfinityQualityIsReportedAndNotBelowL1) {
  Client c = Connect();
  Json params = Json::parse(R"({"object":{"shape":"cylinder"},"max_grasps":3})");
  const Json l1 = c.call("GraspPlan", params);
  params["quality_metric"] = "linf";
  const Json linf = c.call("GraspPlan", params);
  EXPECT_EQ(l1["quality_metric"], "l1");
  EXPECT_EQ(linf["quality_metric"], "linf");
  ASSERT_EQ(l1["grasps"].size(), linf["grasps"].size());
  // Same candidates pass; each one's L-infinity epsilon is at least its L1 epsilon.
  for (const Json& g : linf["grasps"]) {
    for (const Json& h : l1["grasps"]) {
      if (h["candidate"] == g["candidate"]) {
        EXPECT_GE(g["quality"]["epsilon"].get<double>(), h["quality"]["epsilon"].get<double>() - 1e-12);
      }
    }
  }
}

TEST_F(GraspE2eTest, BadRequestsNameTheField) {
  Client c = Connect();
  std::string msg;
  EXPECT_EQ(ErrorCode(c, "GraspPlan", Json::parse(R"({"object":{"shape":"box"},"friction":-1})"), &msg), pc::kInvalidParams);
  EXPECT_NE(msg.find("friction"), std::string::npos) << msg;
  EXPECT_EQ(ErrorCode(c, "GraspPlan", Json::parse(R"({"object":{"shape":"box"},"end_effector":"claw"})"), &msg), pc::kInvalidParams);
  EXPECT_NE(msg.find("end_effector"), std::string::npos) << msg;
  EXPECT_EQ(ErrorCode(c, "GraspPlan", Json::parse(R"({"object":{"shape":"box"},"robot":"jido"})"), &msg), pc::kInvalidParams);
  EXPECT_EQ(ErrorCode(c, "GraspPlan", Json::parse(R"({"object":{"scene_object":"bottle"},"robot":"r2d2"})"), &msg), pc::kNotFound);
  EXPECT_NE(msg.find("r2d2"), std::string::npos) << msg;
  EXPECT_EQ(ErrorCode(c, "GraspPlan", Json::parse(R"({"object":{"shape":"box"},"max_grasps":0})"), &msg), pc::kInvalidParams);
  EXPECT_EQ(ErrorCode(c, "GraspPlan", Json::parse(R"({})"), &msg), pc::kInvalidParams);
  EXPECT_EQ(ErrorCode(c, "GraspPlan", Json::parse(R"({"object":{"shape":"box"},"quality_metric":"l2"})"), &msg), pc::kInvalidParams);
  EXPECT_NE(msg.find("quality_metric"), std::string::npos) << msg;
  // L-infinity with 64-edge cones would need 65^3 sums per grasp: refused before planning.
  EXPECT_EQ(ErrorCode(c, "GraspPlan", Json::parse(R"({"object":{"shape":"box"},"quality_metric":"linf","cone_edges":64})"), &msg),
            pc::kInvalidParams);
  EXPECT_NE(msg.find("cone_edges"), std::string::npos) << msg;
  // An object too large for the hand: planning failed, with the statistics.
  EXPECT_EQ(ErrorCode(c, "GraspPlan", Json::parse(R"({"object":{"shape":"box","params":{"sx":1,"sy":1,"sz":1}}})"), &msg),
            pc::kPlanningFailed);
}

TEST_F(GraspE2eTest, CliGraspPrintsASummaryOrJson) {
  const std::string cli = std::string(IMAP_E2E_CLI) + " --port " + std::to_string(server_->port());
  std::array<char, 4096> buf{};
  auto run = [&](const std::string& cmd, int& code) {
    std::string out;
    FILE* f = popen(cmd.c_str(), "r");
    while (f && fgets(buf.data(), static_cast<int>(buf.size()), f)) out += buf.data();
    code = f ? pclose(f) : -1;
    return out;
  };
  int code = 0;
  std::string out = run(cli + " grasp --shape box --max-grasps 2", code);
  EXPECT_EQ(code, 0) << out;
  EXPECT_NE(out.find("2 grasps (gripper3)"), std::string::npos) << out;
  out = run(cli + " --json grasp --scene-object bottle --robot jido --max-grasps 1", code);
  EXPECT_EQ(code, 0) << out;
  const Json j = Json::parse(out);
  EXPECT_EQ(j["grasps"].size(), 1u);
  EXPECT_TRUE(j["grasps"][0].contains("robot_configuration"));
  out = run(cli + " grasp 2>&1", code);
  EXPECT_NE(code, 0);
  EXPECT_NE(out.find("give exactly one of"), std::string::npos) << out;
}

}  // namespace
}  // namespace imap
