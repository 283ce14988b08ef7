#include "core/scene/self_collision.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <fstream>

#include "core/robot/robot_loader.h"
#include "scene_test_util.h"

namespace imap::scene {
namespace {

std::shared_ptr<const robot::RobotModel> Jido() {
  const auto root = testing::ModelsRoot();
  return robot::LoadRobot(root / "robots" / "jido.json", robot::PackageMap{root, {}});
}

TEST(SelfCollisionTest, AdjacentPairsAndDeterminism) {
  const auto jido = Jido();
  const auto geometry = MakeLinkGeometry(*jido);
  AcmOptions o;
  o.samples = 10000;
  o.seed = 42;
  const AllowedCollisionMatrix a = ComputeAllowedCollisionMatrix(*jido, geometry, o);
  const AllowedCollisionMatrix b = ComputeAllowedCollisionMatrix(*jido, geometry, o);
  EXPECT_TRUE(a == b);  // same seed, same matrix
  auto link = [&](const char* n) { return *jido->FindLink(n); };
  EXPECT_EQ(a.reason(link("base_link"), link("arm_base")), AcmReason::kAdjacent);
  EXPECT_EQ(a.reason(link("arm_link2"), link("arm_link1")), AcmReason::kAdjacent);
  EXPECT_EQ(a.reason(link("gripper_palm"), link("gripper_finger_left")), AcmReason::kAdjacent);
  // The base and the mounting flange can never meet (the flange is on top of the first link).
  EXPECT_EQ(a.reason(link("arm_base"), link("arm_link2")), AcmReason::kNever);
  // The wrist can reach down into the base (see the collision checker test): checked.
  EXPECT_EQ(a.reason(link("base_link"), link("arm_link5")), AcmReason::kChecked);
  EXPECT_EQ(a.reason(link("base_link"), link("gripper_palm")), AcmReason::kChecked);
  // The two fingers never touch (their inner planes stay 2 cm apart).
  EXPECT_EQ(a.reason(link("gripper_finger_left"), link("gripper_finger_right")), AcmReason::kNever);
}

TEST(SelfCollisionTest, CacheRoundTripsAndIsKeyedByTheModel) {
  const auto jido = Jido();
  AcmOptions o;
  o.samples = 500;
  o.seed = 7;
  o.cache_dir = std::filesystem::temp_directory_path() / "imap-acm-cache-test";
  std::filesystem::remove_all(o.cache_dir);
  const auto first = MakeRobotCollisionModel(jido, o);
  const std::filesystem::path file = AcmCacheFile(*jido, o);
  ASSERT_TRUE(std::filesystem::exists(file));
  EXPECT_NE(file.filename().string().find(fmt::format("{:016x}", jido->hash())), std::string::npos);
  const auto second = MakeRobotCollisionModel(jido, o);  // read from the file
  EXPECT_TRUE(first->acm == second->acm);
  EXPECT_EQ(first->self_pairs, second->self_pairs);
  // A corrupt cache (unknown link) is recomputed, not trusted.
  { std::ofstream(file) << "no_such_link base_link never\n"; }
  const auto third = MakeRobotCollisionModel(jido, o);
  EXPECT_TRUE(third->acm == first->acm);
  std::filesystem::remove_all(o.cache_dir);
}

}  // namespace
}  // namespace imap::scene
