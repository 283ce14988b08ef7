#pragma once
/// Independent re-validation of a task plan's motions (pick-and-place, hand-over): every local
/// path re-checked at a tenth of the planning resolution with the collision checker directly,
/// under the contract of core/tasks/task_motions.h, replaying the world as the motions go.

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <ompl/base/ScopedState.h>

#include "core/planning/robot_space.h"
#include "core/planning/validity.h"
#include "core/robot/kinematics.h"
#include "core/scene/collision_checker.h"
#include "core/tasks/holding.h"
#include "core/tasks/task_motions.h"

namespace imap::tasks::testing {

/// The grasp a motion used (by Motion::grasp id).
using GraspOf = std::function<const HeldGrasp&(const Motion&)>;

/// The world's object pose after a held motion ended at q.
inline Eigen::Isometry3d HeldPose(const scene::SceneModel& scene, const Motion& m, const HeldGrasp& g,
                                  const Eigen::VectorXd& q) {
  robot::RobotData data(scene.robots()[static_cast<std::size_t>(m.robot)].model());
  return CalcHeldObjectPose(scene, m.robot, g, q, data);
}

/// Re-checks every motion; returns the world after the last one (object poses, robots' q).
inline scene::SceneState ExpectMotionsValid(std::shared_ptr<const scene::SceneModel> scene,
                                            const scene::SceneState& start, int object,
                                            const std::vector<Motion>& motions, const GraspOf& grasp_of,
                                            double resolution) {
  namespace ob = ompl::base;
  scene::SceneState world = start;
  scene::CollisionData cd(*scene);
  const double fine = resolution / 10.0;
  for (std::size_t k = 0; k < motions.size(); ++k) {
    const Motion& m = motions[k];
    SCOPED_TRACE(::testing::Message() << "motion " << k << " (" << ToString(m.kind) << ", robot " << m.robot << ")");
    EXPECT_GE(m.waypoints.size(), 2u);
    if (m.waypoints.empty()) continue;
    // Continuity: each motion starts where the robot is.
    EXPECT_EQ(m.waypoints.front(), world.q[static_cast<std::size_t>(m.robot)]);
    const scene::RobotInstance& ri = scene->robots()[static_cast<std::size_t>(m.robot)];
    for (const Eigen::VectorXd& q : m.waypoints) EXPECT_TRUE(ri.model().WithinLimits(q, 1e-9));
    const bool held = m.kind == MotionKind::kLift || m.kind == MotionKind::kTransfer || m.kind == MotionKind::kLower;
    const bool away = m.kind == MotionKind::kApproach || m.kind == MotionKind::kRelease ||
                      m.kind == MotionKind::kRetreat;
    scene::SceneState w = world;
    if (held) {
      AttachHeld(*scene, w, m.robot, object, grasp_of(m));
    } else if (away) {
      w.X_WO[static_cast<std::size_t>(object)] = Eigen::Translation3d(1e4, 1e4, 1e4) * Eigen::Isometry3d::Identity();
    }
    const int support_body = m.kind == MotionKind::kTransfer ? -1 : SupportBody(*scene, m.support);
    planning::SpaceOptions so;
    so.plan_hand = true;
    planning::RobotSpace space(ri.collision->robot, m.waypoints.front(), so);
    planning::RobotValidity bound(scene, w, m.robot, space, scene::CollisionFilter{}, fine);
    ob::ScopedState<> a(space.space()), b(space.space()), t(space.space());
    Eigen::VectorXd q = m.waypoints.front();
    robot::RobotData data(ri.model());
    std::string first_pair;
    auto check = [&](const Eigen::VectorXd& qq) {
      if (held && m.kind != MotionKind::kTransfer) {
        // Lift / lower: everything but the object against its support's body.
        scene::CollisionFilter links;
        links.attached = false;
        scene::CollisionFilter rest;
        rest.environment = false;
        const auto p1 = scene::FindCollisions(*scene, w, m.robot, qq, cd, links, 1);
        const auto p2 = scene::FindCollisions(*scene, w, m.robot, qq, cd, rest, 1);
        const bool clear = IsHeldObjectClear(*scene, object, CalcHeldObjectPose(*scene, m.robot, grasp_of(m), qq, data),
                                             support_body, 0.0);
        return p1.empty() && p2.empty() && clear;
      }
      const auto pairs = scene::FindCollisions(*scene, w, m.robot, qq, cd, {}, 1);
      if (!pairs.empty() && first_pair.empty()) first_pair = pairs[0].a + " - " + pairs[0].b;
      return pairs.empty();
    };
    int bad = 0;
    for (std::size_t i = 0; i < m.waypoints.size(); ++i) {
      if (!check(m.waypoints[i])) ++bad;
      if (i == 0) continue;
      space.ToState(m.waypoints[i - 1], a.get());
      space.ToState(m.waypoints[i], b.get());
      const int n = bound.CalcSteps(a.get(), b.get(), fine);
      for (int j = 1; j < n; ++j) {
        space.space()->interpolate(a.get(), b.get(), static_cast<double>(j) / n, t.get());
        space.FromState(t.get(), q);
        if (!check(q)) ++bad;
      }
    }
    EXPECT_EQ(bad, 0) << "colliding states, first: " << first_pair;
    world.q[static_cast<std::size_t>(m.robot)] = m.waypoints.back();
    if (held) world.X_WO[static_cast<std::size_t>(object)] = HeldPose(*scene, m, grasp_of(m), m.waypoints.back());
  }
  return world;
}

}  // namespace imap::tasks::testing
