// CheckWorld / DescribeRobotCollisions: each warning kind on a small scene whose geometry makes
// the expected numbers exact (boxes on a box table, a box wall).
#include "core/scene/world_checks.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <regex>

#include "tests/core/scene/scene_test_util.h"

namespace imap::scene {
namespace {

using ::testing::HasSubstr;
using testing::SceneFromText;

// Table top at z = 0.7 over x, y in [2.5, 3.5] x [-0.5, 0.5]; wall face at x = 0.9; the cubes
// (0.1 m) stand on the table, their origin at their centre.
constexpr const char* kScene = R"({
  "environment": [{"name": "wall", "box": [0.2, 4, 2], "pose": {"xyz": [1.0, 0, 1]}},
                  {"name": "table", "box": [1, 1, 0.7], "pose": {"xyz": [3.0, 0, 0.35]}}],
  "supports": [{"name": "table_top", "top_of": "table"}],
  "objects": [{"name": "cube", "box": [0.1, 0.1, 0.1], "pose": {"xyz": [3.0, 0, 0.75]}},
              {"name": "cube2", "box": [0.1, 0.1, 0.1], "pose": {"xyz": [3.3, 0, 0.75]}}],
  "robots": [{"name": "jido", "model": "robots/jido.json", "base": [0, 0, 0]}]})";

const std::shared_ptr<const SceneModel>& Scene() {
  static const std::shared_ptr<const SceneModel> scene = SceneFromText(kScene);
  return scene;
}

std::vector<std::string> Kinds(const std::vector<WorldWarning>& w) {
  std::vector<std::string> out;
  for (const WorldWarning& x : w) out.push_back(x.kind);
  return out;
}

/// The number before " mm" in `message` (the first one).
double Millimetres(const std::string& message) {
  std::smatch m;
  EXPECT_TRUE(std::regex_search(message, m, std::regex("([0-9.]+) mm"))) << message;
  return m.empty() ? -1.0 : std::stod(m[1]);
}

TEST(WorldChecksTest, TheSceneAsLoadedHasNoWarnings) {
  const SceneState state(*Scene());
  EXPECT_THAT(CheckWorld(*Scene(), state), ::testing::IsEmpty());
}

TEST(WorldChecksTest, AnObjectAboveItsSupportFloatsByTheGap) {
  SceneState state(*Scene());
  const int cube = Scene()->GetObject("cube");
  state.X_WO[static_cast<std::size_t>(cube)].translation().z() += 0.012;
  const auto w = CheckWorld(*Scene(), state);
  ASSERT_EQ(Kinds(w), std::vector<std::string>{"object_floating"});
  EXPECT_THAT(w[0].message, HasSubstr("cube floats 12.0 mm above support 'table_top'"));
  // Within the 5 mm tolerance it rests.
  state.X_WO[static_cast<std::size_t>(cube)].translation().z() -= 0.008;
  EXPECT_THAT(CheckWorld(*Scene(), state), ::testing::IsEmpty());
}

TEST(WorldChecksTest, AnObjectSunkIntoItsSupportPenetratesByTheDepth) {
  SceneState state(*Scene());
  state.X_WO[static_cast<std::size_t>(Scene()->GetObject("cube2"))].translation().z() -= 0.03;
  const auto w = CheckWorld(*Scene(), state);
  ASSERT_EQ(Kinds(w), std::vector<std::string>{"object_penetrating"});
  EXPECT_THAT(w[0].message, HasSubstr("cube2 penetrates support 'table_top' by 30.0 mm"));
}

TEST(WorldChecksTest, AnObjectStackedOnAnotherRestsOnIt) {
  SceneState state(*Scene());
  // cube2 on top of cube, 0.2 mm above its top (z = 0.8): resting within the tolerance.
  state.X_WO[static_cast<std::size_t>(Scene()->GetObject("cube2"))].translation() = Eigen::Vector3d(3.0, 0.0, 0.8502);
  EXPECT_THAT(CheckWorld(*Scene(), state), ::testing::IsEmpty());
}

TEST(WorldChecksTest, AnObjectOverNoSupportIsOffSupport) {
  SceneState state(*Scene());
  state.X_WO[static_cast<std::size_t>(Scene()->GetObject("cube"))].translation() = Eigen::Vector3d(-2.0, 0.0, 1.05);
  const auto w = CheckWorld(*Scene(), state);
  ASSERT_EQ(Kinds(w), std::vector<std::string>{"object_off_support"});
  EXPECT_THAT(w[0].message, HasSubstr("cube stands on no support"));
  EXPECT_NEAR(Millimetres(w[0].message), 1000.0, 1e-6);
  // On the floor it stands.
  state.X_WO[static_cast<std::size_t>(Scene()->GetObject("cube"))].translation().z() = 0.05;
  EXPECT_THAT(CheckWorld(*Scene(), state), ::testing::IsEmpty());
}

TEST(WorldChecksTest, AnObjectInsideTheWallCollidesWithItAndObjectsWithEachOther) {
  SceneState state(*Scene());
  const int cube = Scene()->GetObject("cube"), cube2 = Scene()->GetObject("cube2");
  // 2 cm into the wall's face (x = 0.9), standing on the floor.
  state.X_WO[static_cast<std::size_t>(cube)].translation() = Eigen::Vector3d(0.87, 1.5, 0.05);
  auto w = CheckWorld(*Scene(), state);
  ASSERT_EQ(Kinds(w), std::vector<std::string>{"object_in_collision"});
  EXPECT_THAT(w[0].message, HasSubstr("object/cube - environment/wall, depth"));
  EXPECT_NEAR(Millimetres(w[0].message), 20.0, 0.5);
  // Two cubes overlapping by 4 cm on the table.
  state = SceneState(*Scene());
  state.X_WO[static_cast<std::size_t>(cube2)].translation().x() = 3.06;
  w = CheckWorld(*Scene(), state);
  ASSERT_EQ(Kinds(w), std::vector<std::string>{"object_in_collision"});
  EXPECT_THAT(w[0].message, HasSubstr("object/cube - object/cube2"));
}

TEST(WorldChecksTest, ARobotDrivenIntoTheWallIsInCollisionWithItsDepth) {
  SceneState state(*Scene());
  const int jido = Scene()->GetRobot("jido");
  // The base's front face is at x = 0.4 at base_x = 0, the wall's at 0.9: 3 cm in at 0.53.
  state.q[static_cast<std::size_t>(jido)][0] = 0.53;
  const auto w = CheckWorld(*Scene(), state);
  ASSERT_FALSE(w.empty());
  EXPECT_EQ(w[0].kind, "robot_in_collision");
  EXPECT_THAT(w[0].message, HasSubstr("jido is in collision: jido/base_link - environment/wall, depth"));
  EXPECT_NEAR(Millimetres(w[0].message), 30.0, 0.5);
  const auto pairs = DescribeRobotCollisions(*Scene(), state, jido);
  ASSERT_FALSE(pairs.empty());
  EXPECT_THAT(pairs[0], HasSubstr("jido/base_link - environment/wall, depth"));
  state.q[static_cast<std::size_t>(jido)][0] = 0.0;
  EXPECT_THAT(DescribeRobotCollisions(*Scene(), state, jido), ::testing::IsEmpty());
}

TEST(WorldChecksTest, AJointOutsideItsLimitsIsNamed) {
  SceneState state(*Scene());
  const int jido = Scene()->GetRobot("jido");
  const robot::RobotModel& m = Scene()->robots()[static_cast<std::size_t>(jido)].model();
  const int j = *m.FindQ("arm_joint1");
  state.q[static_cast<std::size_t>(jido)][j] = m.q_upper()[j] + 0.5;
  const auto w = CheckWorld(*Scene(), state);
  ASSERT_FALSE(w.empty());
  EXPECT_EQ(w[0].kind, "joint_outside_limits");
  EXPECT_THAT(w[0].message, HasSubstr("jido joint 'arm_joint1'"));
}

TEST(WorldChecksTest, AnAttachedObjectAwayFromTheHandIsNotTouchingIt) {
  SceneState state(*Scene());
  const int cube = Scene()->GetObject("cube");
  const robot::RobotModel& m = Scene()->robots()[0].model();
  // 5 cm beyond the tool frame (between the fingertips): touching the hand.
  Eigen::Isometry3d X_LO = m.description().tool.X_LT;
  Attach(*Scene(), state, cube, 0, "gripper_palm", X_LO);
  auto w = CheckWorld(*Scene(), state);
  EXPECT_THAT(Kinds(w), ::testing::Not(::testing::Contains("attached_not_touching")));
  // Half a metre beyond it: not touching.
  Detach(*Scene(), state, cube);
  X_LO.translation().z() += 0.5;
  Attach(*Scene(), state, cube, 0, "gripper_palm", X_LO);
  w = CheckWorld(*Scene(), state);
  ASSERT_THAT(Kinds(w), ::testing::Contains("attached_not_touching"));
  for (const WorldWarning& x : w) {
    if (x.kind != "attached_not_touching") continue;
    EXPECT_THAT(x.message, HasSubstr("cube is attached to jido/gripper_palm but"));
    EXPECT_GT(Millimetres(x.message), 300.0);
  }
}

TEST(WorldChecksTest, ScopeRestrictsTheChecks) {
  SceneState state(*Scene());
  state.X_WO[static_cast<std::size_t>(Scene()->GetObject("cube"))].translation().z() += 0.1;
  WorldCheckScope only_cube2;
  only_cube2.objects = {Scene()->GetObject("cube2")};
  only_cube2.robots = {0};
  EXPECT_THAT(CheckWorld(*Scene(), state, {}, only_cube2), ::testing::IsEmpty());
  EXPECT_EQ(CheckWorld(*Scene(), state).size(), 1u);
  // Exactly one object: checked against the robots too, which are not checked whole.
  state = SceneState(*Scene());
  state.X_WO[static_cast<std::size_t>(Scene()->GetObject("cube"))].translation() = Eigen::Vector3d(0.53, 0.0, 0.3);
  state.q[0][0] = 0.53;  // jido in the wall (not looked at), the cube in its base
  WorldCheckScope cube;
  cube.objects = {Scene()->GetObject("cube")};
  cube.exact = true;
  const auto w = CheckWorld(*Scene(), state, {}, cube);
  bool named = false;
  for (const WorldWarning& x : w) {
    EXPECT_THAT(x.message, ::testing::Not(HasSubstr("environment/wall"))) << "jido was checked whole";
    named = named || (x.kind == "robot_in_collision" && x.message.find("jido/base_link - object/cube") != std::string::npos);
  }
  EXPECT_TRUE(named) << ::testing::PrintToString(Kinds(w));
}

}  // namespace
}  // namespace imap::scene
