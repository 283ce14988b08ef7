#pragma once
/// @file
/// The OMPL configuration space of one scene robot (thesis 1.1.1) and the mapping between OMPL
/// states and the RobotModel configuration vector q (robot_model.h for its layout).
///
/// Components, in this order (those that exist and are planned):
///   - the mobile base as SE(2) (x [m], y [m], yaw [rad]). A differential-drive base is planned
///     with this holonomic approximation (no Reeds-Shepp steering; documented deviation from the
///     thesis' steering method of 5.4);
///   - every bounded joint entry (revolute, prismatic) in one bounded RealVector space [rad, m];
///   - every continuous joint as its own SO(2) [rad].
/// Entries that are not planned (the base when `plan_base` is false: the arm-only sub-space;
/// the hand when `plan_hand` is false; passive joints, RobotModel::passive_q(), always) keep the
/// values of a template configuration.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>
#include <memory>
#include <ompl/base/StateSampler.h>
#include <ompl/base/StateSpace.h>
#include <string>
#include <vector>

#include "core/common/rng.h"
#include "core/robot/robot_model.h"

namespace imap::planning {

/// Which configuration entries are planned.
struct SpaceOptions {
  bool plan_base = true;   ///< false: arm-only sub-space, the base stays at the template's pose
  bool plan_arm = true;    ///< false: base-only space, the arm stays at the template's (travel) pose
  bool plan_hand = false;  ///< plan the end-effector joints (those moving only end-effector links)
  /// Region of the base position (x, y) [m] in the robot's mount frame; empty: the model's
  /// base bounds. Intersected with the model's bounds.
  Eigen::AlignedBox2d base_region;
};

/// How one planned entry is represented.
enum class EntryKind { kBaseX, kBaseY, kBaseYaw, kBounded, kContinuous };

/// The configuration space of one robot. One per planning problem: SetSamplerSeed changes the
/// OMPL space's sampler allocator; otherwise read-only.
class RobotSpace {
 public:
  /// Builds the space for `robot`; `q_template` (size num_q, within limits) gives the values of
  /// the entries that are not planned. Throws imap::InvalidArgument for a bad template or when
  /// nothing is planned.
  RobotSpace(std::shared_ptr<const robot::RobotModel> robot, const Eigen::VectorXd& q_template,
             const SpaceOptions& options = {});

  const robot::RobotModel& robot() const { return *robot_; }
  const std::shared_ptr<const robot::RobotModel>& robot_ptr() const { return robot_; }
  const SpaceOptions& options() const { return options_; }
  /// The OMPL state space (a CompoundStateSpace).
  const ompl::base::StateSpacePtr& space() const { return space_; }
  /// Values of the entries that are not planned.
  const Eigen::VectorXd& q_template() const { return q_template_; }
  /// Configuration indices of the planned entries, in state order (base, bounded, continuous).
  const std::vector<int>& planned() const { return planned_; }
  const std::vector<EntryKind>& kinds() const { return kinds_; }
  /// Number of planned entries (the dimension of the space).
  int dimension() const { return static_cast<int>(planned_.size()); }
  /// True when q's non-planned entries equal the template (bit-exact).
  bool MatchesTemplate(const Eigen::VectorXd& q) const;
  /// First non-planned entry of q differing from the template, or -1.
  int FirstTemplateMismatch(const Eigen::VectorXd& q) const;

  /// Writes the planned entries of q into `state` (sizes checked by the caller).
  void ToState(const Eigen::VectorXd& q, ompl::base::State* state) const;
  /// Writes the planned entries of `state` into q (other entries are left as they are).
  void FromState(const ompl::base::State* state, Eigen::VectorXd& q) const;
  /// Planned entries as a flat vector (state order) / back.
  void ToReals(const ompl::base::State* state, double* reals) const;
  void FromReals(const double* reals, ompl::base::State* state) const;
  /// The space's metric on two flat vectors (ToReals layout): the same sums as the OMPL space's
  /// distance() (SE(2): |dxy| + 0.5 |dyaw|; bounded entries: Euclidean; each continuous joint:
  /// its angle), without the virtual calls, for scans over many states.
  double RealsDistance(const double* a, const double* b) const;
  /// RealsDistance(a, b) when it is below `bound`; otherwise some value >= bound, found without
  /// summing every entry once the partial sums (a lower bound) reach it (nearest-node scans).
  double RealsDistanceBelow(const double* a, const double* b, double bound) const;

  /// Stable hash of the robot model, the planned entries, the template's fixed entries, the
  /// base region and the options (keys roadmap caches).
  std::uint64_t hash() const { return hash_; }

 private:
  std::shared_ptr<const robot::RobotModel> robot_;
  SpaceOptions options_;
  Eigen::VectorXd q_template_;
  std::vector<int> planned_;
  std::vector<EntryKind> kinds_;
  int num_bounded_ = 0;
  int num_continuous_ = 0;
  int base_component_ = -1;
  int bounded_component_ = -1;
  int first_continuous_component_ = -1;
  ompl::base::StateSpacePtr space_;
  std::uint64_t hash_ = 0;
};

/// A uniform state sampler for a RobotSpace drawing from imap::Rng, so that a seed gives the same
/// samples whatever other OMPL objects exist in the process (ompl::RNG seeds every new generator
/// from one process-wide sequence).
class SeededStateSampler : public ompl::base::StateSampler {
 public:
  SeededStateSampler(const RobotSpace& space, std::uint64_t seed);
  void sampleUniform(ompl::base::State* state) override;
  /// Uniform in the box of half-width `distance` (per coordinate) around `near`, clamped to bounds.
  void sampleUniformNear(ompl::base::State* state, const ompl::base::State* near, double distance) override;
  /// Normal around `mean` with standard deviation `std_dev` per coordinate, clamped to bounds.
  void sampleGaussian(ompl::base::State* state, const ompl::base::State* mean, double std_dev) override;

 private:
  const RobotSpace& robot_space_;
  imap::Rng random_;
  std::vector<double> lower_, upper_, reals_;
};

/// Installs on `space.space()` a sampler allocator handing out SeededStateSamplers whose seeds
/// are Rng::Derive(seed, n) for the n-th allocation (deterministic in single-threaded planners).
void SetSamplerSeed(const RobotSpace& space, std::uint64_t seed);

}  // namespace imap::planning
