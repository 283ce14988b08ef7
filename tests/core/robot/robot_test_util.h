#pragma once
/// Helpers for the robot tests: the bundled models and random configurations.

#include <filesystem>
#include <memory>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/robot/robot_loader.h"
// test_support.h trips -Wrange-loop-construct on GCC 12 (reported to the lead).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wrange-loop-construct"
#include "test_support.h"
#pragma GCC diagnostic pop

namespace imap::robot::testing {

inline std::filesystem::path RobotsDir() { return imap::testing::SourceDir() / "deploy" / "models" / "robots"; }

inline std::shared_ptr<const RobotModel> LoadBundled(const std::string& name) {
  return LoadRobot(RobotsDir() / (name + ".json"), PackageMap{RobotsDir(), {}});
}

/// Uniform random configuration within limits (unbounded entries in [-pi, pi]).
inline Eigen::VectorXd RandomConfiguration(const RobotModel& model, Rng& rng) {
  Eigen::VectorXd q(model.num_q());
  for (int i = 0; i < model.num_q(); ++i) {
    const double lo = std::isfinite(model.q_lower()[i]) ? model.q_lower()[i] : -M_PI;
    const double hi = std::isfinite(model.q_upper()[i]) ? model.q_upper()[i] : M_PI;
    q[i] = rng.Uniform(lo, hi);
  }
  return q;
}

/// max(position error [m], rotation angle [rad]) between two poses.
inline double PoseError(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  return std::max((A.translation() - B.translation()).norm(),
                  Eigen::AngleAxisd(A.linear().transpose() * B.linear()).angle());
}

}  // namespace imap::robot::testing
