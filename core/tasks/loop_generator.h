#pragma once
/// @file
/// Random loop generator for two mobile manipulators holding one object (thesis 2.3.2 and
/// 2.4.1, algorithms 4-6; Cortés, Siméon, Laumond 2002; Cortés, Siméon 2003): the closed
/// chain robot 1 - object - robot 2 - floor. The object pose is the active part: its
/// orientation is drawn first, then its position, (x, y) in the caller's rectangle and z in
/// the closure interval -- the heights at which both tool frames lie inside the sphere shells
/// of their arms' reach around the shoulders of bases standing on the floor. The arms are the
/// passive chains: for each robot, base placements are drawn in the annulus where the shell
/// meets the tool's height (numeric arms with a wrist point: the wrist point's shell, tighter,
/// and the base's own links tested before any IK) and the arm IK gives all its solutions
/// (analytic arms; a numeric arm gives one per restart). Pairs of solutions free of collision are exchange
/// configurations (a hand-over can take place there; figure 2.8's roadmap nodes).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "core/common/stop_token.h"
#include "core/tasks/holding.h"
#include "core/tasks/operator.h"

namespace imap::tasks {

/// The two passive chains and the object they close.
struct LoopProblem {
  int object = -1;
  int robot_a = -1;  ///< e.g. the giver; a mobile base is required
  HeldGrasp grasp_a;
  int robot_b = -1;  ///< e.g. the receiver (robot or human model); a mobile base is required
  HeldGrasp grasp_b;
  Eigen::Vector2d xy_lower{0.0, 0.0};  ///< bounds of the object's (x, y) in W [m]
  Eigen::Vector2d xy_upper{0.0, 0.0};
  Eigen::Vector2d z_bounds{0.3, 1.8};  ///< bounds of the object's height in W [m]
  /// Keep the object's orientation R_WO = Rz(yaw) * R_upright (e.g. a glass stays upright);
  /// otherwise the orientation is uniform over SO(3).
  bool keep_upright = true;
  Eigen::Matrix3d R_upright = Eigen::Matrix3d::Identity();
};

/// Settings of SampleExchangeConfigurations.
struct LoopOptions {
  int count = 4;                 ///< exchange configurations wanted
  int max_object_samples = 300;  ///< object poses drawn at most
  int base_samples = 12;         ///< base placements per chain and object pose
  int max_chain_solutions = 16;  ///< collision-free arm solutions kept per chain and object pose
  int numeric_restarts = 2;      ///< numeric IK solves per base placement (distinct solutions)
  double yaw_spread = M_PI / 4;  ///< base yaw within +- this of facing the tool [rad]
  std::uint64_t seed = 1;        ///< object sample s draws from stream Derive(seed, s)
  /// Numeric arms: few restarts, the base samples already vary the start; a stalled start
  /// is abandoned (robot::NumericIkOptions::stall_iterations).
  robot::NumericIkOptions numeric{.max_iterations = 60, .max_restarts = 2, .stall_iterations = 8};
};

/// One closed-chain configuration.
struct ExchangeConfiguration {
  Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();  ///< object pose
  Eigen::VectorXd q_a;  ///< robot_a, tool at X_WO * grasp_a.X_OT, hand from the grasp
  Eigen::VectorXd q_b;  ///< robot_b, tool at X_WO * grasp_b.X_OT
};

/// Result of SampleExchangeConfigurations.
struct LoopResult {
  OperatorStatus status;
  std::vector<ExchangeConfiguration> configurations;  ///< in sampling order
  int object_samples = 0;
  int closure_empty = 0;      ///< object poses with an empty closure interval
  int object_collisions = 0;  ///< object poses colliding with the world
  int no_chain_solution = 0;  ///< object poses where one arm had no collision-free solution
  int pair_collisions = 0;    ///< solution pairs rejected because the robots collide
};

/// Algorithm 6 repeated until options.count exchange configurations are found (each object
/// pose contributes at most one, the first free pair, so the set spreads over poses), or
/// max_object_samples are drawn, or a stop. Collision rules: each robot as in
/// IsHoldingInCollision with the object attached to it and the other holder ignored; the two
/// robots against each other; the object against the environment, the other objects and
/// any third robot (at its state configuration). Only the two hands may touch the object.
/// Throws imap::InvalidArgument for bad indices, equal robots, a fixed base, empty bounds,
/// or data not built for the robots.
LoopResult SampleExchangeConfigurations(const scene::SceneModel& scene, const scene::SceneState& state,
                                        const LoopProblem& problem, HoldingData& data_a, HoldingData& data_b,
                                        const LoopOptions& options = {}, const StopToken& stop = {});

/// True when `x` is still an exchange configuration of `problem` in `state` under the collision
/// rules of SampleExchangeConfigurations (x.q_a and x.q_b are taken as they are: the caller
/// keeps them with the problem's grasps, e.g. ExchangeCache). For re-checking learnt
/// configurations in a world where objects or robots have moved.
bool IsExchangeValid(const scene::SceneModel& scene, const scene::SceneState& state, const LoopProblem& problem,
                     const ExchangeConfiguration& x, HoldingData& data_a, HoldingData& data_b);

}  // namespace imap::tasks
