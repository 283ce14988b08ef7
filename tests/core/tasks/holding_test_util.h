#pragma once
/// Shared checks of the tasks tests: a holding configuration re-validated independently.

#include <gtest/gtest.h>

#include "core/robot/kinematics.h"
#include "core/scene/collision_checker.h"
#include "core/tasks/holding.h"

namespace imap::tasks::testing {

/// Forward kinematics recomputed: the tool of `robot` at q is at X_WO * X_OT within 1e-6.
inline void ExpectToolAtGrasp(const scene::SceneModel& scene, int robot, const Eigen::VectorXd& q,
                              const Eigen::Isometry3d& X_WO, const HeldGrasp& g) {
  const scene::RobotInstance& inst = scene.robots()[static_cast<std::size_t>(robot)];
  robot::RobotData data(inst.model());
  robot::CalcForwardKinematics(inst.model(), q, data, inst.X_WM);
  const Eigen::Isometry3d X_WT = robot::CalcToolPose(inst.model(), data);
  const Eigen::Isometry3d want = X_WO * g.X_OT;
  EXPECT_LT((X_WT.translation() - want.translation()).norm(), 1e-6);
  EXPECT_LT((X_WT.linear() - want.linear()).norm(), 1e-6);
  EXPECT_TRUE(inst.model().WithinLimits(q, 1e-9));
  for (const auto& [i, v] : g.hand_q) EXPECT_EQ(q[i], v);
}

/// The robot's links free of collision (everything, the held object excluded) and the object
/// free of every robot link except the hand's, re-checked with FindCollisions: the object is
/// attached, so only the hand is exempt from touching it.
inline void ExpectHoldingFree(const scene::SceneModel& scene, const scene::SceneState& state, int robot, int object,
                              const Eigen::VectorXd& q, const HeldGrasp& g) {
  scene::SceneState held = state;
  AttachHeld(scene, held, robot, object, g);
  scene::CollisionData cd(scene);
  scene::CollisionFilter links;
  links.attached = false;
  const auto pairs = scene::FindCollisions(scene, held, robot, q, cd, links);
  EXPECT_TRUE(pairs.empty()) << (pairs.empty() ? "" : pairs[0].a + " - " + pairs[0].b);
  scene::CollisionFilter object_vs_rest;
  object_vs_rest.environment = false;
  const auto pairs2 = scene::FindCollisions(scene, held, robot, q, cd, object_vs_rest);
  EXPECT_TRUE(pairs2.empty()) << (pairs2.empty() ? "" : pairs2[0].a + " - " + pairs2[0].b);
}

}  // namespace imap::tasks::testing
