#pragma once
/// @file
/// Numeric inverse kinematics for any serial chain: damped least squares (Wampler 1986;
/// Buss, "Introduction to inverse kinematics with Jacobian transpose, pseudoinverse and
/// damped least squares methods", 2004) with joint-limit clamping and random restarts
/// drawn from imap::Rng, so a seed gives the same answer everywhere.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "core/common/rng.h"
#include "core/robot/kinematics.h"
#include "core/robot/robot_model.h"

namespace imap::robot {

/// The movable entries between a chain's base link and the frame it positions.
struct IkChain {
  int base_link = 0;             ///< frame the target is not relative to; only for bookkeeping
  int tip_link = 0;              ///< link carrying the target frame
  Eigen::Isometry3d X_LT = Eigen::Isometry3d::Identity();  ///< target frame on tip_link
  std::vector<int> q_indices;    ///< configuration entries moved by the solver, ascending
};

/// The sidecar's arm chain, from arm.base_link to the tool frame. Throws imap::InvalidArgument
/// when the robot has no arm or the chain has more than kMaxChainDof entries.
IkChain MakeArmChain(const RobotModel& model);
/// A chain from `base_link` to `tip_link` (names), target frame X_LT on the tip.
IkChain MakeChain(const RobotModel& model, const std::string& base_link, const std::string& tip_link,
                  const Eigen::Isometry3d& X_LT = Eigen::Isometry3d::Identity());

/// Maximum number of entries a chain may move (the solver's matrices live on the stack).
inline constexpr int kMaxChainDof = 16;

/// Solver settings.
struct NumericIkOptions {
  int max_iterations = 100;          ///< per start
  int max_restarts = 30;             ///< random starts after the seed
  double position_tolerance = 1e-9;  ///< [m]
  double orientation_tolerance = 1e-9;  ///< [rad]
  double damping = 1e-3;             ///< lambda of DLS [m]
  double max_step = 0.4;             ///< largest joint step per iteration (inf-norm) [rad or m]
  /// Abandon a start when its error (position [m] + orientation [rad]) has not dropped below
  /// stall_ratio times its best value for this many iterations in a row (a local minimum or a
  /// joint limit: more iterations would not help); 0 = never.
  int stall_iterations = 0;
  double stall_ratio = 0.99;  ///< in (0, 1]
};

/// Outcome of SolveIkNumeric.
struct NumericIkResult {
  bool solved = false;
  double position_error = 0.0;     ///< [m] at the returned q
  double orientation_error = 0.0;  ///< [rad]
  int iterations = 0;              ///< total over all starts
  int starts = 0;                  ///< seed included
};

/// Moves the chain's entries of q (in: seed, out: best found; other entries untouched) so
/// that the chain's target frame reaches X_WT (T in world), within joint limits. The base of
/// the robot is at X_WM (see CalcForwardKinematics). Uses and overwrites `data`.
/// Throws imap::InvalidArgument for a q of the wrong size.
NumericIkResult SolveIkNumeric(const RobotModel& model, const IkChain& chain, const Eigen::Isometry3d& X_WT,
                               Eigen::VectorXd& q, RobotData& data, Rng& rng,
                               const NumericIkOptions& options = {},
                               const Eigen::Isometry3d& X_WM = Eigen::Isometry3d::Identity());

}  // namespace imap::robot
