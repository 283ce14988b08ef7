#pragma once
/// Helpers for the planning tests: the default scene, named configurations and an independent
/// path check at a finer resolution.

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <fmt/format.h>
#include <string>
#include <vector>

#include "core/planning/motion_planner.h"
#include "core/planning/validity.h"
#include "core/scene/scene_test_util.h"

namespace imap::planning::testing {

using imap::scene::testing::DefaultScene;
using imap::scene::testing::SceneFromText;

/// Robot `robot`'s start configuration with the base at (x, y, yaw).
inline Eigen::VectorXd WithBase(const scene::SceneModel& scene, int robot, double x, double y, double yaw) {
  Eigen::VectorXd q = scene.robots()[static_cast<std::size_t>(robot)].q_start;
  q[0] = x;
  q[1] = y;
  q[2] = yaw;
  return q;
}

/// Re-checks every segment of `waypoints` at `resolution` [m] with a fresh validity object (all
/// entries planned, full collision filter) in `state`. Returns the first bad segment or -1.
inline int FirstInvalidSegment(const std::shared_ptr<const scene::SceneModel>& scene, const scene::SceneState& state,
                               int robot, const std::vector<Eigen::VectorXd>& waypoints, double resolution) {
  const auto& ri = scene->robots()[static_cast<std::size_t>(robot)];
  SpaceOptions all;
  all.plan_hand = true;
  RobotSpace space(ri.collision->robot, waypoints.front(), all);
  RobotValidity validity(scene, state, robot, space, scene::CollisionFilter{}, resolution);
  ompl::base::State* a = space.space()->allocState();
  ompl::base::State* b = space.space()->allocState();
  int bad = -1;
  space.ToState(waypoints.front(), a);
  if (!validity.IsValid(a)) bad = 0;
  for (std::size_t i = 0; bad < 0 && i + 1 < waypoints.size(); ++i) {
    space.ToState(waypoints[i], a);
    space.ToState(waypoints[i + 1], b);
    if (!validity.CheckMotion(a, b, resolution)) bad = static_cast<int>(i);
  }
  space.space()->freeState(a);
  space.space()->freeState(b);
  return bad;
}

}  // namespace imap::planning::testing

namespace imap::planning::testing {

/// A 10 m x 4 m room split by a 0.3 m thick wall at x = 5 with a door of `gap` metres
/// (y in [2 - gap/2, 2 + gap/2]); jido at (2, 2, 0) with its default travel arm pose.
inline std::string NarrowPassageScene(double gap) {
  const double lo = 2.0 - gap / 2, hi = 2.0 + gap / 2;
  return fmt::format(R"({{
    "name": "narrow",
    "environment": [
      {{"name": "floor", "pose": {{"xyz": [5.0, 2.0, -0.011]}}, "box": [10.0, 4.0, 0.02]}},
      {{"name": "outer", "shapes": [
        {{"box": [10.0, 0.1, 1.0], "pose": {{"xyz": [5.0, -0.05, 0.5]}}}},
        {{"box": [10.0, 0.1, 1.0], "pose": {{"xyz": [5.0, 4.05, 0.5]}}}},
        {{"box": [0.1, 4.2, 1.0], "pose": {{"xyz": [-0.05, 2.0, 0.5]}}}},
        {{"box": [0.1, 4.2, 1.0], "pose": {{"xyz": [10.05, 2.0, 0.5]}}}}]}},
      {{"name": "divider", "shapes": [
        {{"box": [0.3, {0}, 2.0], "pose": {{"xyz": [5.0, {1}, 1.0]}}}},
        {{"box": [0.3, {2}, 2.0], "pose": {{"xyz": [5.0, {3}, 1.0]}}}}]}}
    ],
    "robots": [{{"name": "jido", "model": "robots/jido.json", "base": [2.0, 2.0, 0.0],
      "configuration": {{"arm_joint2": -0.3, "arm_joint3": 2.2, "arm_joint5": 1.2, "gripper_joint": 0.04}}}}]
  }})",
                     lo, lo / 2, 4.0 - hi, (4.0 + hi) / 2);
}

}  // namespace imap::planning::testing
