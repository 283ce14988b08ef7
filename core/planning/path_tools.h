#pragma once
/// @file
/// Operations on geometric paths shared by the planners: deterministic shortcutting (the job
/// of OMPL's PathSimplifier, whose shortcut draws come from OMPL's process-wide RNG — ours come
/// from imap::Rng so a seed gives the same path), re-validation at a resolution, and the
/// conversion to configuration waypoints.

#include <Eigen/Core>
#include <ompl/geometric/PathGeometric.h>
#include <vector>

#include "core/common/rng.h"
#include "core/common/stop_token.h"
#include "core/planning/validity.h"

namespace imap::planning {

/// Shortcutting (Geraerts & Overmars 2007, "Creating high-quality paths for motion planning"):
/// `attempts` times pick two waypoints i < j at random and, when the local path between them
/// is valid, drop the waypoints in between; then drop every waypoint whose neighbours see
/// each other. Endpoints are kept bit-exact. Stops early when `stop` fires. The waypoints must
/// be valid: local paths are checked by RobotValidity::CheckMotionCertified (CheckMotion's
/// verdict with fewer queries).
void ShortcutPath(ompl::geometric::PathGeometric& path, const RobotValidity& validity, Rng& rng, int attempts,
                  const StopToken& stop = {});

/// True when every state and every local path of `path` is valid at `resolution` [m] (first
/// state included). *bad_segment receives the index of the first invalid segment (or -1).
bool ValidatePath(const ompl::geometric::PathGeometric& path, const RobotValidity& validity, double resolution,
                  int* bad_segment = nullptr);

/// Waypoints as full configurations: the space's template for non-planned entries, the first
/// and last replaced by `q_start` and `q_goal` verbatim; continuous joints unwrapped so that
/// consecutive waypoints differ by less than pi.
std::vector<Eigen::VectorXd> PathToConfigurations(const ompl::geometric::PathGeometric& path, const RobotSpace& space,
                                                  const Eigen::VectorXd& q_start, const Eigen::VectorXd& q_goal);

/// Length of `path` in the space's metric (sum of state distances).
double CalcPathLength(const ompl::geometric::PathGeometric& path);

}  // namespace imap::planning
