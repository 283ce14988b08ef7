#include "core/scene/collision_checker.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fcl/broadphase/broadphase_dynamic_AABB_tree.h>
#include <fcl/geometry/shape/box.h>
#include <fcl/geometry/shape/cylinder.h>
#include <fcl/geometry/shape/sphere.h>
#include <fcl/narrowphase/collision.h>
#include <fcl/narrowphase/distance.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <thread>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/scene/collision_geometry.h"
#include "scene_test_util.h"

namespace imap::scene {
namespace {

using ::testing::HasSubstr;
using testing::DefaultScene;
using testing::SceneFromText;

bool HasPair(const std::vector<CollisionPair>& pairs, const std::string& a, const std::string& b) {
  for (const CollisionPair& p : pairs) {
    if ((p.a == a && p.b == b) || (p.a == b && p.b == a)) return true;
  }
  return false;
}

Eigen::VectorXd JidoQ(const SceneModel& scene, int r, std::initializer_list<std::pair<const char*, double>> v) {
  const robot::RobotModel& m = scene.robots()[static_cast<std::size_t>(r)].model();
  Eigen::VectorXd q = Eigen::VectorXd::Zero(m.num_q());
  for (const auto& [n, x] : v) q[*m.FindQ(n)] = x;
  return q;
}

TEST(CollisionCheckerTest, ArmThroughTheTableTopCollidesWithTheTable) {
  const auto scene = DefaultScene();
  SceneState state(*scene);
  CollisionData data(*scene);
  const int jido = scene->GetRobot("jido");
  // Base under the living table (body 0.6 m high, under the 0.71 m top), arm straight up: the
  // first arm link spans z 0.717..0.917 at (1.7, 2.0), through the top slab (z 0.71..0.75).
  const Eigen::VectorXd q = JidoQ(*scene, jido, {{"base_x", 1.5}, {"base_y", 2.0}});
  EXPECT_TRUE(IsInCollision(*scene, state, jido, q, data));
  const auto pairs = FindCollisions(*scene, state, jido, q, data);
  EXPECT_TRUE(HasPair(pairs, "jido/arm_link1", "environment/living_table"));
  // The camera mast on the base goes through the top too; the base body fits under it.
  EXPECT_TRUE(HasPair(pairs, "jido/base_link", "environment/living_table"));
  CollisionFilter no_env;
  no_env.environment = false;
  EXPECT_FALSE(IsInCollision(*scene, state, jido, q, data, no_env));
}

TEST(CollisionCheckerTest, ArmFoldedIntoTheBaseIsSelfCollision) {
  const auto scene = DefaultScene();
  SceneState state(*scene);
  CollisionData data(*scene);
  const int jido = scene->GetRobot("jido");
  // Upper arm backwards (-94 deg), forearm straight down: the wrist centre comes down to
  // z = 0.917 - 0.48 = 0.437 at x = 0.2 - 0.45 sin(94 deg) = -0.249, inside the base box.
  const Eigen::VectorXd q = JidoQ(*scene, jido, {{"base_x", 2.6}, {"base_y", 1.0}, {"arm_joint2", -94.0 * M_PI / 180.0},
                                                 {"arm_joint3", -86.0 * M_PI / 180.0}});
  robot::RobotData& rd = data.robot_data(jido);
  EXPECT_TRUE(IsInCollision(*scene, state, jido, q, data));
  const Eigen::Vector3d p_W5 = rd.X_WL[static_cast<std::size_t>(*scene->robots()[0].model().FindLink("arm_link5"))].translation();
  EXPECT_NEAR(p_W5.x() - 2.6, 0.2 - 0.45 * std::sin(94.0 * M_PI / 180.0), 1e-9);
  EXPECT_LT(p_W5.z(), 0.6);
  const auto pairs = FindCollisions(*scene, state, jido, q, data);
  bool self_with_base = false;
  for (const CollisionPair& p : pairs) self_with_base |= (p.a == "jido/base_link" || p.b == "jido/base_link");
  EXPECT_TRUE(self_with_base);
  CollisionFilter self_only;
  self_only.environment = self_only.objects = self_only.other_robots = false;
  EXPECT_TRUE(IsInCollision(*scene, state, jido, q, data, self_only));
}

TEST(CollisionCheckerTest, RobotsCollideWithEachOtherAndWithObjects) {
  const auto scene = DefaultScene();
  SceneState state(*scene);
  CollisionData data(*scene);
  const int jido = scene->GetRobot("jido");
  // Drive jido onto the human standing at (4, 2).
  Eigen::VectorXd q = state.q[static_cast<std::size_t>(jido)];
  q[0] = 4.0;
  q[1] = 2.0;
  const auto pairs = FindCollisions(*scene, state, jido, q, data);
  EXPECT_TRUE(HasPair(pairs, "jido/base_link", "human/pelvis"));
  CollisionFilter no_robots;
  no_robots.other_robots = false;
  EXPECT_FALSE(IsInCollision(*scene, state, jido, q, data, no_robots));
  // A movable object put inside jido's base.
  SceneState moved(*scene);
  const int mug = scene->GetObject("mug");
  moved.X_WO[static_cast<std::size_t>(mug)].translation() = Eigen::Vector3d(2.6, 1.0, 0.3);
  EXPECT_TRUE(HasPair(FindCollisions(*scene, moved, jido, moved.q[static_cast<std::size_t>(jido)], data), "jido/base_link",
                      "object/mug"));
}

/// jido at the origin, arm straight up (gripper tips at 2.05 m), a wall whose face is 0.5 m in
/// front of the base and a ceiling at 2.95 m.
constexpr const char* kSmallScene = R"({
  "environment": [{"name": "wall", "box": [0.2, 4, 2], "pose": {"xyz": [1.0, 0, 1]}},
                  {"name": "ceiling", "box": [4, 4, 0.1], "pose": {"xyz": [0, 0, 3.0]}}],
  "objects": [{"name": "rod", "box": [0.04, 0.04, 1.2], "pose": {"xyz": [-1.5, 0, 0.6]}}],
  "robots": [{"name": "jido", "model": "robots/jido.json", "base": [0, 0, 0]}]})";

TEST(CollisionCheckerTest, ClearanceIsTheBaseToWallDistance) {
  const auto scene = SceneFromText(kSmallScene);
  SceneState state(*scene);
  CollisionData data(*scene);
  const Clearance c = CalcClearance(*scene, state, 0, state.q[0], data);
  // Base front face at x = 0.4, wall face at x = 0.9. The arm is at x <= 0.29, the tool at z 2.2.
  EXPECT_NEAR(c.distance, 0.5, 1e-6);
  EXPECT_EQ(c.robot_part, "jido/base_link");
  EXPECT_EQ(c.obstacle, "environment/wall");
  EXPECT_NEAR(c.p_W_robot.x(), 0.4, 1e-6);
  EXPECT_NEAR(c.p_W_obstacle.x(), 0.9, 1e-6);
  // Driving 0.3 m towards the wall leaves 0.2 m.
  Eigen::VectorXd q = state.q[0];
  q[0] = 0.3;
  EXPECT_NEAR(CalcClearance(*scene, state, 0, q, data).distance, 0.2, 1e-6);
}

TEST(CollisionCheckerTest, AttachedObjectMovesWithTheLinkAndCollides) {
  const auto scene = SceneFromText(kSmallScene);
  SceneState state(*scene);
  CollisionData data(*scene);
  const int rod = scene->GetObject("rod");
  const robot::RobotModel& m = scene->robots()[0].model();
  // Hold the rod along the tool axis, 0.1 m beyond the tool frame: it spans 0.1..1.3 above it.
  Eigen::Isometry3d X_LO = m.description().tool.X_LT;
  X_LO.translation().z() += 0.7;
  Attach(*scene, state, rod, 0, "gripper_palm", X_LO);
  EXPECT_THAT([&] { Attach(*scene, state, rod, 0, "gripper_palm", X_LO); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("already attached")));
  // Arm straight up: tool frame at z 2.037, rod top at 3.337 > ceiling bottom 2.95.
  EXPECT_TRUE(HasPair(FindCollisions(*scene, state, 0, state.q[0], data), "object/rod", "environment/ceiling"));
  CollisionFilter no_attached;
  no_attached.attached = false;
  EXPECT_FALSE(IsInCollision(*scene, state, 0, state.q[0], data, no_attached));
  // Rotating joint 1 by 90 deg rotates the rod about the vertical axis through the arm base.
  Eigen::VectorXd q = state.q[0];
  q[*m.FindQ("arm_joint2")] = 0.6;
  const Eigen::Isometry3d X_before = [&] { SceneState s = state; s.q[0] = q; return CalcObjectPose(*scene, s, rod); }();
  q[*m.FindQ("arm_joint1")] = M_PI_2;
  state.q[0] = q;
  const Eigen::Isometry3d X_after = CalcObjectPose(*scene, state, rod);
  const Eigen::Vector3d axis_point(0.2, 0.0, 0.0);
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(M_PI_2, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  EXPECT_TRUE(X_after.translation().isApprox(axis_point + Rz * (X_before.translation() - axis_point), 1e-12));
  EXPECT_TRUE(X_after.linear().isApprox(Rz * X_before.linear(), 1e-12));
  // Detach leaves it where it is.
  Detach(*scene, state, rod);
  EXPECT_TRUE(state.X_WO[static_cast<std::size_t>(rod)].isApprox(X_after, 1e-12));
  EXPECT_THROW(Detach(*scene, state, rod), InvalidArgument);
}

TEST(CollisionCheckerTest, GraspedObjectDoesNotCollideWithTheHandHoldingIt) {
  const auto scene = SceneFromText(kSmallScene);
  SceneState state(*scene);
  CollisionData data(*scene);
  const int rod = scene->GetObject("rod");
  Eigen::Isometry3d X_LO = scene->robots()[0].model().description().tool.X_LT;
  X_LO.translation().z() += 0.55;
  Attach(*scene, state, rod, 0, "gripper_palm", X_LO);
  // The rod starts 5 cm below the tool frame, between the fingertips (end-effector links): allowed.
  CollisionFilter self_only;
  self_only.environment = self_only.objects = self_only.other_robots = false;
  EXPECT_FALSE(IsInCollision(*scene, state, 0, state.q[0], data, self_only));
  // Pushed 0.2 m further into the hand it reaches the wrist (arm_link6), which is not allowed.
  Detach(*scene, state, rod);
  X_LO.translation().z() -= 0.2;
  Attach(*scene, state, rod, 0, "gripper_palm", X_LO);
  EXPECT_TRUE(HasPair(FindCollisions(*scene, state, 0, state.q[0], data, self_only), "object/rod", "jido/arm_link6"));
}

TEST(CollisionCheckerTest, ThreadsWithTheirOwnDataAgree) {
  const auto scene = DefaultScene();
  const int jido = scene->GetRobot("jido");
  const robot::RobotModel& m = scene->robots()[static_cast<std::size_t>(jido)].model();
  std::vector<Eigen::VectorXd> qs;
  Rng rng(3);
  for (int i = 0; i < 200; ++i) {
    Eigen::VectorXd q(m.num_q());
    q[0] = rng.Uniform(0.5, 4.5);
    q[1] = rng.Uniform(0.5, 3.5);
    q[2] = rng.Uniform(-M_PI, M_PI);
    for (int k = 3; k < m.num_q(); ++k) q[k] = rng.Uniform(m.q_lower()[k], m.q_upper()[k]);
    qs.push_back(q);
  }
  std::vector<int> a(qs.size()), b(qs.size());
  const SceneState state(*scene);
  auto run = [&](std::vector<int>& out) {
    CollisionData data(*scene);
    for (std::size_t i = 0; i < qs.size(); ++i) out[i] = IsInCollision(*scene, state, jido, qs[i], data);
  };
  std::thread t1(run, std::ref(a)), t2(run, std::ref(b));
  t1.join();
  t2.join();
  EXPECT_EQ(a, b);
  int hits = 0;
  for (int x : a) hits += x;
  EXPECT_GT(hits, 0);
  EXPECT_LT(hits, static_cast<int>(qs.size()));
}

TEST(CollisionCheckerTest, BadInputIsRejected) {
  const auto scene = DefaultScene();
  SceneState state(*scene);
  CollisionData data(*scene);
  EXPECT_THAT([&] { IsInCollision(*scene, state, 7, state.q[0], data); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("robot index 7 out of range")));
  EXPECT_THAT([&] { IsInCollision(*scene, state, 0, Eigen::VectorXd::Zero(2), data); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("must have 10 entries, got 2")));
}

}  // namespace
}  // namespace imap::scene

namespace imap::scene {
namespace {

// A copy of a primitive FCL shape grown by `delta` [m] (shrunk when negative); meshes as they are.
std::shared_ptr<fcl::CollisionGeometryd> Grown(const fcl::CollisionGeometryd& g, double delta) {
  switch (g.getNodeType()) {
    case fcl::GEOM_SPHERE: return std::make_shared<fcl::Sphered>(static_cast<const fcl::Sphered&>(g).radius + delta);
    case fcl::GEOM_BOX:
      return std::make_shared<fcl::Boxd>(static_cast<const fcl::Boxd&>(g).side + Eigen::Vector3d::Constant(2 * delta));
    case fcl::GEOM_CYLINDER: {
      const auto& c = static_cast<const fcl::Cylinderd&>(g);
      return std::make_shared<fcl::Cylinderd>(c.radius + delta, c.lz + 2 * delta);
    }
    default: return nullptr;
  }
}

// Mesh objects against sphere and box link shapes go through our MeshCollider
// (collision_geometry.h); FCL decides every shape pair here directly as the oracle. The
// default scene's meshes (mug, glass, banana, ...) are placed at random round one shape of
// one of jido's end-effector links at its start configuration, and that link alone is
// tested. FCL's box-triangle test is GJK with a 1e-6 tolerance, so the oracle's answer is
// taken from the link's shapes shrunk by 1e-6 (a hit) and grown by 1e-6 (a miss): answers
// closer to touching than that are not compared.
TEST(CollisionCheckerTest, MeshObjectsAgainstLinkShapesAnswerAsFcl) {
  const auto scene = DefaultScene();
  const int jido = scene->GetRobot("jido");
  const RobotInstance& inst = scene->robots()[static_cast<std::size_t>(jido)];
  const robot::RobotModel& model = inst.model();
  SceneState state(*scene);
  CollisionData data(*scene);
  const Eigen::VectorXd q = state.q[static_cast<std::size_t>(jido)];
  ASSERT_FALSE(IsInCollision(*scene, state, jido, q, data));
  const std::vector<Eigen::Isometry3d> X_WL = data.robot_data(jido).X_WL;
  std::vector<int> ee;
  for (const std::string& name : model.description().end_effector.links) {
    const int l = model.GetLink(name, "ee");
    if (!inst.collision->link_geometry[static_cast<std::size_t>(l)].empty()) ee.push_back(l);
  }
  ASSERT_FALSE(ee.empty());
  Rng rng(5);
  int compared = 0, hits = 0, sphere_decided = 0;
  for (std::size_t o = 0; o < scene->objects().size(); ++o) {
    const Body& object = scene->objects()[o];
    if (object.mesh == nullptr) continue;
    for (int i = 0; i < 400; ++i) {
      SceneState s = state;
      for (std::size_t k = 0; k < s.X_WO.size(); ++k) s.X_WO[k].translation() += Eigen::Vector3d(50.0, 0, 0);
      const int l = ee[rng.UniformIndex(ee.size())];
      const auto& link_shapes = inst.collision->link_geometry[static_cast<std::size_t>(l)];
      const PlacedGeometry& shape = link_shapes[rng.UniformIndex(link_shapes.size())];
      const Eigen::Isometry3d X_WS = X_WL[static_cast<std::size_t>(l)] * shape.X_BG;
      // A random facet of the object, facing the shape's centre from a random direction, its
      // centroid up to 1.3 times the shape's bounding radius away (spheres: their radius).
      const bool sphere = shape.geometry->getNodeType() == fcl::GEOM_SPHERE;
      const double size = sphere ? static_cast<const fcl::Sphered&>(*shape.geometry).radius : shape.geometry->aabb_radius;
      Eigen::Vector3d u(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
      if (sphere) {
        // Fingertip spheres mostly overlap their finger's box: come from a direction where the
        // sphere sticks out of the link's other shapes (a ball of a third of the radius at the
        // sphere's surface that way touches none of them), where only the sphere decides.
        const fcl::Sphered probe(size / 3.0);
        for (int k = 0; k < 100; ++k) {
          u = Eigen::Vector3d(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1)).normalized();
          Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
          X_WB.translation() = X_WS.translation() + size * u;
          bool clear = true;
          for (const PlacedGeometry& other : link_shapes) {
            if (&other == &shape) continue;
            fcl::CollisionRequestd request;
            fcl::CollisionResultd result;
            fcl::collide(&probe, X_WB, other.geometry.get(), X_WL[static_cast<std::size_t>(l)] * other.X_BG, request,
                         result);
            clear = clear && !result.isCollision();
          }
          if (clear) break;
        }
      }
      u.normalize();
      const int f = static_cast<int>(rng.UniformIndex(static_cast<std::uint64_t>(object.mesh->num_triangles())));
      const Eigen::Matrix3d R = Eigen::AngleAxisd(rng.Uniform(-3.14, 3.14), u).toRotationMatrix() *
                                Eigen::Quaterniond::FromTwoVectors(object.mesh->FaceNormal(f), -u).toRotationMatrix();
      Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
      X_WO.linear() = R;
      X_WO.translation() = X_WS.translation() + u * size * rng.Uniform(0.5, 1.3) - R * object.mesh->FaceCentroid(f);
      s.X_WO[o] = X_WO;
      CollisionFilter filter;
      filter.self = filter.environment = filter.other_robots = filter.attached = false;
      const std::vector<int> only{l};
      filter.links = only;
      const bool ours = IsInCollision(*scene, s, jido, q, data, filter);
      // The oracle: FCL on the link's shapes shrunk and grown by 1e-6.
      auto fcl_hits = [&](double delta) {
        for (const PlacedGeometry& lg : link_shapes) {
          const auto g = Grown(*lg.geometry, delta);
          for (const PlacedGeometry& og : object.shapes) {
            fcl::CollisionRequestd request;
            fcl::CollisionResultd result;
            fcl::collide(g != nullptr ? g.get() : lg.geometry.get(), X_WL[static_cast<std::size_t>(l)] * lg.X_BG,
                         og.geometry.get(), X_WO * og.X_BG, request, result);
            if (result.isCollision()) return true;
          }
        }
        return false;
      };
      const bool sure_hit = fcl_hits(-1e-6);
      const bool sure_miss = !fcl_hits(1e-6);
      if (!sure_hit && !sure_miss) continue;
      ++compared;
      hits += sure_hit;
      EXPECT_EQ(ours, sure_hit) << object.name << " link " << model.links()[static_cast<std::size_t>(l)].name
                                << " trial " << i;
      // Hits that only a sphere decides (the link's other shapes grown by 1e-6 miss).
      if (sure_hit && sphere) {
        bool other_hit = false;
        for (const PlacedGeometry& lg : link_shapes) {
          if (&lg == &shape) continue;
          const auto g = Grown(*lg.geometry, 1e-6);
          for (const PlacedGeometry& og : object.shapes) {
            fcl::CollisionRequestd request;
            fcl::CollisionResultd result;
            fcl::collide(g != nullptr ? g.get() : lg.geometry.get(), X_WL[static_cast<std::size_t>(l)] * lg.X_BG,
                         og.geometry.get(), X_WO * og.X_BG, request, result);
            other_hit = other_hit || result.isCollision();
          }
        }
        sphere_decided += !other_hit;
      }
    }
  }
  EXPECT_GT(compared, 2000);
  EXPECT_GT(hits, compared / 10);
  EXPECT_LT(hits, 9 * compared / 10);
  EXPECT_GT(sphere_decided, 50);
}

}  // namespace
}  // namespace imap::scene

namespace imap::scene {
namespace {

// A random configuration of robot r near its start: the base within 1 m of it, every joint in
// its range.
Eigen::VectorXd RandomNear(const SceneModel& scene, int r, Rng& rng) {
  const RobotInstance& inst = scene.robots()[static_cast<std::size_t>(r)];
  const robot::RobotModel& m = inst.model();
  Eigen::VectorXd q = inst.q_start;
  for (int k = 0; k < m.num_base_q(); ++k) q[k] += rng.Uniform(-1.0, 1.0);
  for (int k = m.num_base_q(); k < m.num_q(); ++k) {
    const double lo = std::isfinite(m.q_lower()[k]) ? m.q_lower()[k] : -M_PI;
    const double hi = std::isfinite(m.q_upper()[k]) ? m.q_upper()[k] : M_PI;
    q[k] = rng.Uniform(lo, hi);
  }
  return q;
}

// The next configuration of a query sequence: as the robot grasp stage and the planners make
// them, one entry changed (a finger closing), the base only, the arm only, or all of them.
Eigen::VectorXd NextConfiguration(const SceneModel& scene, int r, const Eigen::VectorXd& q, Rng& rng) {
  const robot::RobotModel& m = scene.robots()[static_cast<std::size_t>(r)].model();
  const Eigen::VectorXd fresh = RandomNear(scene, r, rng);
  Eigen::VectorXd next = q;
  switch (rng.UniformIndex(5)) {
    case 0: {
      const int k = static_cast<int>(rng.UniformIndex(static_cast<std::uint64_t>(m.num_q())));
      next[k] = fresh[k];
      break;
    }
    case 1:
      for (int k = 0; k < m.num_base_q(); ++k) next[k] = fresh[k];
      break;
    case 2:
      for (int k = m.num_base_q(); k < m.num_q(); ++k) next[k] = fresh[k];
      break;
    case 3:
      break;  // the same configuration again
    default:
      next = fresh;
  }
  return next;
}

bool SameBitsAs(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b) {
  return std::memcmp(a.data(), b.data(), sizeof(double) * 16) == 0;
}

// The checker recomputes only the joints a configuration change moves, and reuses revolute
// rotations at unchanged values: its link and joint poses must be those of a full forward
// kinematics, bit for bit, whatever the sequence of queries.
TEST(CollisionCheckerTest, IncrementalKinematicsIsFullForwardKinematicsBitForBit) {
  const auto scene = DefaultScene();
  const SceneState state(*scene);
  CollisionData data(*scene);
  Rng rng(11);
  for (int r = 0; r < static_cast<int>(scene->robots().size()); ++r) {
    const RobotInstance& inst = scene->robots()[static_cast<std::size_t>(r)];
    robot::RobotData full(inst.model());
    Eigen::VectorXd q = inst.q_start;
    for (int i = 0; i < 600; ++i) {
      q = NextConfiguration(*scene, r, q, rng);
      IsInCollision(*scene, state, r, q, data);
      robot::CalcForwardKinematics(inst.model(), q, full, inst.X_WM);
      const robot::RobotData& got = data.robot_data(r);
      for (std::size_t l = 0; l < full.X_WL.size(); ++l) {
        ASSERT_TRUE(SameBitsAs(got.X_WL[l], full.X_WL[l])) << inst.name << " link " << l << " query " << i;
      }
      for (std::size_t j = 0; j < full.X_WJ.size(); ++j) {
        ASSERT_TRUE(SameBitsAs(got.X_WJ[j], full.X_WJ[j])) << inst.name << " joint " << j << " query " << i;
        ASSERT_EQ(std::memcmp(&got.joint_value[j], &full.joint_value[j], sizeof(double)), 0);
      }
    }
  }
}

// The checker keeps shapes where they were placed when their link's pose has not changed and,
// for a query with a link filter, places only the links it needs: one CollisionData answering a
// long mixed sequence of queries (filters with and without links, self pairs on and off,
// object placement tests in between) must answer each as a fresh CollisionData does.
TEST(CollisionCheckerTest, ReusedDataAnswersAsFreshDataOnMixedQueries) {
  const auto scene = DefaultScene();
  const SceneState state(*scene);
  CollisionData reused(*scene);
  Rng rng(12);
  int hits = 0, queries = 0;
  for (int r = 0; r < static_cast<int>(scene->robots().size()); ++r) {
    const RobotInstance& inst = scene->robots()[static_cast<std::size_t>(r)];
    const int num_links = inst.model().num_links();
    Eigen::VectorXd q = inst.q_start;
    for (int i = 0; i < 400; ++i) {
      q = NextConfiguration(*scene, r, q, rng);
      CollisionFilter filter;
      std::vector<int> links;
      if (rng.UniformIndex(2) == 0) {
        for (int l = 0; l < num_links; ++l) {
          if (rng.UniformIndex(3) == 0) links.push_back(l);
        }
        filter.links = links;
      }
      filter.self = rng.UniformIndex(3) != 0;
      filter.environment = rng.UniformIndex(4) != 0;
      filter.objects = rng.UniformIndex(4) != 0;
      if (rng.UniformIndex(8) == 0) {  // an object placement test moves the object's shapes
        const int o = static_cast<int>(rng.UniformIndex(scene->objects().size()));
        Eigen::Isometry3d X_WO = state.X_WO[static_cast<std::size_t>(o)];
        X_WO.translation() += Eigen::Vector3d(rng.Uniform(-0.2, 0.2), rng.Uniform(-0.2, 0.2), 0.0);
        IsObjectInCollision(*scene, state, o, X_WO, reused);
      }
      CollisionData fresh(*scene);
      const bool expected = IsInCollision(*scene, state, r, q, fresh, filter);
      ASSERT_EQ(IsInCollision(*scene, state, r, q, reused, filter), expected) << inst.name << " query " << i;
      // The other robots' queries see this robot fully placed.
      const int other = (r + 1) % static_cast<int>(scene->robots().size());
      const Eigen::VectorXd& q_other = state.q[static_cast<std::size_t>(other)];
      SceneState moved = state;
      moved.q[static_cast<std::size_t>(r)] = q;
      CollisionData fresh_other(*scene);
      ASSERT_EQ(IsInCollision(*scene, moved, other, q_other, reused),
                IsInCollision(*scene, moved, other, q_other, fresh_other)) << inst.name << " query " << i;
      hits += expected;
      ++queries;
    }
  }
  EXPECT_GT(hits, queries / 10);
  EXPECT_LT(hits, queries - queries / 10);
}

// Box pairs separated on one of FCL's box-box axes are answered without FCL (the narrow phase
// only computes contact points after its axis tests): jido's base links (two boxes and a
// cylinder) at random poses across the flat, many of them touching walls, table legs, the
// counter, the shelf, against FCL deciding every shape pair directly, with no box prefilter.
TEST(CollisionCheckerTest, BaseLinksAgainstTheEnvironmentAnswerAsFcl) {
  const auto scene = DefaultScene();
  const int jido = scene->GetRobot("jido");
  const RobotInstance& inst = scene->robots()[static_cast<std::size_t>(jido)];
  const robot::RobotModel& model = inst.model();
  const SceneState state(*scene);
  CollisionData data(*scene);
  robot::RobotData rd(model);
  std::vector<fcl::CollisionObjectd*> env;
  scene->environment_manager().getObjects(env);
  const std::vector<int> links = {model.GetLink("base_link", "base"), model.GetLink("arm_base", "base")};
  CollisionFilter filter;
  filter.links = links;
  filter.self = filter.objects = filter.other_robots = filter.attached = false;
  Rng rng(21);
  int hits = 0;
  const int n = 6000;
  for (int i = 0; i < n; ++i) {
    Eigen::VectorXd q = inst.q_start;
    q[0] = rng.Uniform(0.0, 9.0);
    q[1] = rng.Uniform(0.0, 4.0);
    q[2] = rng.Uniform(-M_PI, M_PI);
    robot::CalcForwardKinematics(model, q, rd, inst.X_WM);
    bool expected = false;
    for (const int l : links) {
      for (const PlacedGeometry& g : inst.collision->link_geometry[static_cast<std::size_t>(l)]) {
        fcl::CollisionObjectd shape(std::const_pointer_cast<fcl::CollisionGeometryd>(g.geometry),
                                    rd.X_WL[static_cast<std::size_t>(l)] * g.X_BG);
        for (fcl::CollisionObjectd* e : env) {
          fcl::CollisionRequestd request;
          fcl::CollisionResultd result;
          expected = expected || fcl::collide(&shape, e, request, result) > 0;
        }
      }
    }
    ASSERT_EQ(IsInCollision(*scene, state, jido, q, data, filter), expected) << "sample " << i;
    hits += expected;
  }
  EXPECT_GT(hits, n / 10);
  EXPECT_LT(hits, n - n / 10);
}

}  // namespace
}  // namespace imap::scene
