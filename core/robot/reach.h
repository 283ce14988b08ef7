#pragma once
/// @file
/// Whole-robot reach (thesis 3.2.1, fig. 3.2): place the mobile base in the grasp reachable
/// zone (GRZ) -- the annulus around the object's centre whose radii come from the arm's
/// minimal and maximal reach -- facing the object or side-on, then solve the arm IK.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/common/rng.h"
#include "core/robot/ik_analytic.h"
#include "core/robot/ik_numeric.h"
#include "core/robot/kinematics.h"
#include "core/robot/robot_model.h"

namespace imap::robot {

/// Distance from the arm's reach centre C to the tool origin over the arm's joint ranges [m].
struct ArmReach {
  double min = 0.0;
  double max = 0.0;
  /// C in the arm base frame B: the shoulder point (analytic arm) or the first arm joint's origin.
  Eigen::Vector3d p_BC = Eigen::Vector3d::Zero();
  /// Numeric arms whose last joints' axes all meet in one point W (a wrist centre, >= 2
  /// revolute joints): W is then fixed in the tool frame, so the tool pose alone places it,
  /// and only the joints before the wrist move it relative to C. Base placements are drawn
  /// in W's shell, and a tool pose whose W lies outside it is rejected without IK.
  bool has_wrist = false;
  Eigen::Vector3d p_TW = Eigen::Vector3d::Zero();  ///< W in the tool frame T [m]
  double wrist_min = 0.0;  ///< smallest |C W| over the arm's joint ranges [m]
  double wrist_max = 0.0;  ///< largest |C W| [m]
};

/// Arm reach: exact wrist-centre shell plus the wrist-to-tool length for an analytic arm;
/// otherwise the extremes over `samples` random arm configurations drawn from `rng`, widened
/// by kReachMargin (sampling never hits the extremes exactly and the shells only prefilter),
/// and the wrist point W when the arm has one (ArmReach::has_wrist). Cost: `samples` forward
/// kinematics; compute it once per robot and pass it in ReachOptions::arm_reach.
ArmReach CalcArmReach(const RobotModel& model, Rng& rng, int samples = 2000);

/// CalcArmReach(*model, rng, samples) with rng = Rng(seed), computed once per (model, seed,
/// samples) and then served from a process-wide memo while `model` lives (a numeric arm's
/// reach costs `samples` forward kinematics, ~1.7 ms for the human at 2000). Entries are keyed
/// by the model's ownership (a weak_ptr, never its address), so a freed model's entry cannot
/// answer for a model later allocated at the same address; entries of freed models are pruned.
/// Thread-safe; the value is the one CalcArmReach returns (deterministic for the seed).
/// Throws InvalidArgument for a null model or samples <= 0.
ArmReach CalcArmReachShared(const std::shared_ptr<const RobotModel>& model, std::uint64_t seed,
                            int samples = 2000);

/// Links whose collision geometry the tool pose alone places in the world, whatever the
/// configuration that reaches it: the tool link, links below it through fixed joints only, and
/// ancestors of the tool link every shape of which is carried by the joints between the link and
/// the tool link: all of them fixed, or the shape a sphere centred on the axis of each revolute
/// one and no other kind between (a spherical wrist's housing centred on the wrist point).
/// Where such geometry collides at one configuration reaching a tool pose it collides at all of
/// them (up to rounding: geometry exactly touching an obstacle may be found free at one and in
/// collision at another), so a whole-robot reach search for that pose can stop at once.
/// Links without geometry are left out; ascending link indices. Cost O(links x depth).
std::vector<int> FindToolPlacedLinks(const RobotModel& model);

/// Relative widening of sampled reach extremes: max * (1 + m), min * (1 - m).
inline constexpr double kReachMargin = 0.01;

/// Exact arm reach of an analytic arm from its solver (no sampling, no allocation).
ArmReach CalcArmReach(const SphericalWristIk& ik);

/// Settings of FindReachingConfiguration.
struct ReachOptions {
  int max_base_samples = 300;   ///< base placements tried
  bool allow_side_on = true;    ///< also try the base at +-90 deg to the object direction
  /// Numeric arms: base placements given to the IK at most (each solve costs about
  /// numeric.max_iterations * (max_restarts + 1) forward kinematics, so a pose that cannot
  /// be reached must fail after few of them; the placements themselves vary the start).
  int max_numeric_base_samples = 24;
  /// For arms without an analytic solver: one start from the seed and one random restart,
  /// few iterations (DLS converges in tens of iterations when it converges at all), a start
  /// abandoned once it stalls.
  NumericIkOptions numeric{.max_iterations = 60, .max_restarts = 1, .stall_iterations = 8};
  /// A test of each base placement before the IK (q with the base entries set, the arm at its
  /// seed), e.g. the base's own links free of collision: it must reject only placements that
  /// `filter` would reject for every arm configuration.
  std::function<bool(const Eigen::VectorXd& q)> base_filter;
  /// The arm's reach (CalcArmReach) when the caller caches it; computed per call otherwise
  /// (numeric arms: 2000 forward kinematics).
  std::optional<ArmReach> arm_reach;
  /// Asked before each base placement: true ends the search (found == false), e.g. once
  /// `filter` has learnt that no configuration can pass (the tool-placed links collide).
  std::function<bool()> abandon;
};

/// Returns true when a full configuration is acceptable (e.g. collision-free).
using ConfigurationFilter = std::function<bool(const Eigen::VectorXd& q)>;

/// Result of FindReachingConfiguration.
struct ReachResult {
  bool found = false;
  Eigen::VectorXd q;        ///< full configuration (base + arm + hand) when found
  int base_samples = 0;     ///< placements tried
  int ik_solutions = 0;     ///< arm IK solutions examined
  std::string reason;       ///< why nothing was found
};

/// Finds a full configuration whose tool frame is at X_WT. For a mobile base, samples base
/// poses with the arm base at horizontal distance r from p_WO (object centre, W) with r in
/// the GRZ annulus, within the base bounds; for a numeric arm with a wrist point the annulus
/// is W's (tool pose known, so W is), the base yaw faces W within +-90 deg (allow_side_on),
/// and a W outside its shell fails at once, before any IK. options.base_filter runs before
/// each IK. For a fixed base, solves the arm IK only.
/// Entries outside the base and arm keep their values from `q_start`. Among the arm
/// solutions the one closest to q_start that passes `filter` is taken. `ik` may be null
/// (numeric IK is used then). Expected failure is a status (found == false, reason).
ReachResult FindReachingConfiguration(const RobotModel& model, const SphericalWristIk* ik,
                                      const Eigen::Isometry3d& X_WT, const Eigen::Vector3d& p_WO,
                                      const Eigen::VectorXd& q_start, RobotData& data, Rng& rng,
                                      const ReachOptions& options = {}, const ConfigurationFilter& filter = {},
                                      const Eigen::Isometry3d& X_WM = Eigen::Isometry3d::Identity());

}  // namespace imap::robot
