#pragma once
/// @file
/// The motions of a manipulation task (thesis 2.1.6 transit and transfer, 2.3.1 the grasped
/// object as part of the robot, 5.3.4 the approach): what PickPlace and HandOver return, and
/// the planner of each kind of motion on top of core/planning.
///
/// Each motion is a list of full configurations of one robot, its first waypoint the last of
/// the robot's previous motion. What a motion is collision-free against (the contract a test
/// re-checks, see ExpectMotionValid in the tests):
///   - kTransit: the robot alone in the world (the object resting where it is).
///   - kApproach, kRelease, kRetreat: the robot alone, the grasped object out of the way (the
///     hand touches it at the grasp); the straight segments are IK waypoints of a straight tool
///     motion, the base fixed.
///   - kLift, kLower: the object attached to the tool at the grasp; everything checked except
///     the object against the body of the support it leaves or reaches (it touches it at one
///     end). Straight vertical tool motions, the base fixed.
///   - kTransfer: the object attached, everything checked (it is part of the robot).
/// Local paths between waypoints are checked at the task's resolution (validity.h).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "core/common/stop_token.h"
#include "core/planning/motion_planner.h"
#include "core/robot/ik_numeric.h"
#include "core/robot/kinematics.h"
#include "core/scene/scene_model.h"
#include "core/tasks/holding.h"
#include "core/tasks/operator.h"

namespace imap::tasks {

/// What a motion does.
enum class MotionKind {
  kTransit,   ///< the robot alone between grasps (hand open; a first transit may only open it)
  /// The open hand straight along the approach axis onto the grasp, then closing (only the
  /// closing when no straight approach is free: the transit then ends at the open grasp).
  kApproach,
  kLift,      ///< the object held, straight up off its support
  kTransfer,  ///< the object held (attached), from one holding configuration to another
  kLower,     ///< the object held, straight down onto its support
  kRelease,   ///< the fingers open
  kRetreat,   ///< the open hand straight back along the approach axis
};

/// "transit", "approach", "lift", "transfer", "lower", "release", "retreat".
std::string_view ToString(MotionKind kind);

/// One motion of a task plan.
struct Motion {
  MotionKind kind = MotionKind::kTransit;
  int robot = -1;
  int object = -1;  ///< the object held (kLift, kTransfer, kLower) or grasped/released; -1 none
  int grasp = -1;   ///< HeldGrasp::id of the grasp used (-1 for none)
  int support = -1; ///< kLift / kLower: the support left or reached (-1: none)
  std::vector<Eigen::VectorXd> waypoints;  ///< full configurations of `robot`
  double length = 0.0;                     ///< in the state-space metric (m + rad)
  /// kTransit / kTransfer: the planner that found it (roadmap or its RRT-Connect fallback).
  planning::PlannerType solved_by = planning::PlannerType::kRrtConnect;
};

/// Settings shared by the motion planners of a task.
struct MotionOptions {
  planning::PlannerType planner = planning::PlannerType::kRrtConnect;
  /// The robot's warm roadmap when planner == kRoadmap (null: RRT-Connect instead).
  std::shared_ptr<planning::Roadmap> roadmap;
  double resolution = 0.02;        ///< motion check resolution [m]
  double approach_distance = 0.1;  ///< straight approach and retreat length [m]
  int approach_steps = 10;         ///< IK waypoints of a straight approach / retreat
  double lift_height = 0.04;       ///< straight lift off / down onto a support [m]
  int lift_steps = 8;              ///< IK waypoints of a lift / lower
  std::uint64_t seed = 1;
};

/// Plans the motions of one robot in a task, appending them to a list. Every call takes the
/// world it plans in (object poses, the other robots, attachments); the robot's own entry of
/// state.q is ignored. The time limit of each call is what remains before `deadline`.
class MotionPlanner {
 public:
  MotionPlanner(std::shared_ptr<const scene::SceneModel> scene, int robot, const MotionOptions& options,
                std::chrono::steady_clock::time_point deadline, StopToken stop);

  /// Transit from q_from to the pre-grasp, then the straight approach onto q_grasp (the hand
  /// entries of q_grasp closed at the end): a kTransit and a kApproach motion. When the robot
  /// has a named open posture (RobotModel::open_hand()) and q_from's hand is not in it, a first
  /// kTransit of two waypoints opens the hand where it is (checked in `world`, the object
  /// resting), and the transit and approach move the open hand; without one, the hand moves as
  /// q_from has it. `object` rests in `world` (not attached).
  OperatorStatus Reach(const scene::SceneState& world, const Eigen::VectorXd& q_from, const Eigen::VectorXd& q_grasp,
                       const HeldGrasp& grasp, int object, std::vector<Motion>& out);

  /// Straight up by lift_height from q_grasp holding `object` (resting in `world` on `support`):
  /// a kLift motion; *q_lifted is its end.
  OperatorStatus Lift(const scene::SceneState& world, const Eigen::VectorXd& q_grasp, const HeldGrasp& grasp,
                      int object, int support, std::vector<Motion>& out, Eigen::VectorXd* q_lifted);

  /// The straight vertical line from lift_height above q_place (the object held, base fixed)
  /// down to q_place: `lowering.front()` is the transfer's goal, then Lower() checks and adds
  /// it. False when IK fails.
  bool CalcLowering(const Eigen::VectorXd& q_place, std::vector<Eigen::VectorXd>& lowering);

  /// The kLower motion along `lowering` (CalcLowering), the object reaching `support`.
  OperatorStatus Lower(const scene::SceneState& world, std::vector<Eigen::VectorXd> lowering, const HeldGrasp& grasp,
                       int object, int support, std::vector<Motion>& out);

  /// Transfer from q_a to q_b holding `object` with `grasp` (not attached in `world`; attached
  /// here): a kTransfer motion.
  OperatorStatus Transfer(const scene::SceneState& world, const Eigen::VectorXd& q_a, const Eigen::VectorXd& q_b,
                          const HeldGrasp& grasp, int object, std::vector<Motion>& out);

  /// Opens the hand at q_grasp to the robot's named open posture (RobotModel::open_hand();
  /// entries it does not set: the hand values of q_open_hand), then retreats straight back
  /// along the approach axis by approach_distance: a kRelease and a kRetreat motion; *q_end is
  /// where the robot ends. `object` is out of the way for both (it stays where it is in `world`,
  /// or is held by another robot there).
  OperatorStatus Release(const scene::SceneState& world, const Eigen::VectorXd& q_grasp,
                         const Eigen::VectorXd& q_open_hand, const HeldGrasp& grasp, int object,
                         std::vector<Motion>& out, Eigen::VectorXd* q_end);

  /// Seconds left before the deadline (>= 1 ms).
  double remaining() const;

 private:
  /// IK waypoints of a straight tool translation by offset_W from q0 (base and hand fixed).
  bool ToolLine(const Eigen::VectorXd& q0, const Eigen::Vector3d& offset_W, int steps,
                std::vector<Eigen::VectorXd>& line);
  /// Checks a line holding `object` (lift/lower semantics); empty reason when valid.
  std::string CheckHeldLine(const scene::SceneState& world, const std::vector<Eigen::VectorXd>& line,
                            const HeldGrasp& grasp, int object, int support);
  /// Checks a line of the robot alone with `object` out of the way; `plan_hand` for the opening.
  std::string CheckFreeLine(const scene::SceneState& world, const std::vector<Eigen::VectorXd>& line, int object,
                            bool plan_hand);
  planning::PathRequest MakeRequest(const scene::SceneState& world) const;
  /// Appends a held motion (kLift, kLower) along `line`.
  void AddHeldMotion(MotionKind kind, std::vector<Eigen::VectorXd> line, const HeldGrasp& grasp, int object,
                     int support, std::vector<Motion>& out) const;
  double Length(const std::vector<Eigen::VectorXd>& line, bool plan_hand) const;

  std::shared_ptr<const scene::SceneModel> scene_;
  int robot_;
  MotionOptions options_;
  std::chrono::steady_clock::time_point deadline_;
  StopToken stop_;
  std::uint64_t calls_ = 0;  ///< derives each call's seed
  robot::IkChain chain_;     ///< the arm's chain for the straight tool lines
  robot::RobotData kinematics_;  ///< FK scratch of the tool lines
};

}  // namespace imap::tasks
