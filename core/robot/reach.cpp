#include "core/robot/reach.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/common/check.h"

namespace imap::robot {

ArmReach CalcArmReach(const SphericalWristIk& ik) {
  ArmReach reach;
  reach.p_BC = ik.p_BS();
  reach.min = std::max(0.0, ik.min_wrist_reach() - ik.wrist_to_tool());
  reach.max = ik.max_wrist_reach() + ik.wrist_to_tool();
  return reach;
}

ArmReach CalcArmReach(const RobotModel& model, Rng& rng, int samples) {
  ArmReach reach;
  if (model.description().arm.ik == IkKind::kAnalyticSphericalWrist) return CalcArmReach(SphericalWristIk(model));
  IMAP_CHECK_ARG(samples > 0, fmt::format("CalcArmReach: samples must be > 0, got {}", samples));
  const IkChain chain = MakeArmChain(model);
  RobotData data(model);
  Eigen::VectorXd q = model.NeutralConfiguration();
  for (int i = 0; i < model.num_base_q(); ++i) q[i] = 0.0;
  reach.min = std::numeric_limits<double>::infinity();
  // The reach centre C is the first arm joint's origin (the shoulder), fixed in B whatever the
  // arm joints: distances from it bound the tool far more tightly than from B's origin.
  int first_child = -1;
  for (const Joint& j : model.joints()) {
    if (!chain.q_indices.empty() && j.q_index == chain.q_indices.front()) first_child = j.child_link;
  }
  bool have_centre = false;
  for (int s = 0; s < samples; ++s) {
    for (int i : chain.q_indices) {
      const double lo = std::isfinite(model.q_lower()[i]) ? model.q_lower()[i] : -M_PI;
      const double hi = std::isfinite(model.q_upper()[i]) ? model.q_upper()[i] : M_PI;
      q[i] = rng.Uniform(lo, hi);
    }
    CalcForwardKinematics(model, q, data);
    const Eigen::Isometry3d X_WB = data.X_WL[static_cast<std::size_t>(chain.base_link)];
    const Eigen::Vector3d p_WT = data.X_WL[static_cast<std::size_t>(chain.tip_link)] * chain.X_LT.translation();
    if (!have_centre) {
      if (first_child >= 0) reach.p_BC = X_WB.inverse() * data.X_WL[static_cast<std::size_t>(first_child)].translation();
      have_centre = true;
    }
    const double d = (X_WB.inverse() * p_WT - reach.p_BC).norm();
    reach.min = std::min(reach.min, d);
    reach.max = std::max(reach.max, d);
  }
  return reach;
}

ReachResult FindReachingConfiguration(const RobotModel& model, const SphericalWristIk* ik,
                                      const Eigen::Isometry3d& X_WT, const Eigen::Vector3d& p_WO,
                                      const Eigen::VectorXd& q_start, RobotData& data, Rng& rng,
                                      const ReachOptions& options, const ConfigurationFilter& filter,
                                      const Eigen::Isometry3d& X_WM) {
  model.CheckConfiguration(q_start, "FindReachingConfiguration q_start");
  IMAP_CHECK_ARG(options.max_base_samples > 0,
                 fmt::format("FindReachingConfiguration: max_base_samples must be > 0, got {}", options.max_base_samples));
  ReachResult result;
  const IkChain chain = MakeArmChain(model);
  const int base_link = chain.base_link;
  std::vector<int> arm_q;
  if (ik != nullptr) arm_q.assign(ik->q_indices().begin(), ik->q_indices().end());

  // Tries the arm IK with the base entries already set in q; true when accepted.
  auto try_arm = [&](Eigen::VectorXd& q) {
    CalcForwardKinematics(model, q, data, X_WM);
    if (ik != nullptr) {
      const Eigen::Isometry3d X_BT = data.X_WL[static_cast<std::size_t>(base_link)].inverse() * X_WT;
      IkSolutions sols;
      const int n = ik->Solve(X_BT, sols);
      result.ik_solutions += n;
      std::array<int, IkSolutions::kMaxSolutions> order{};
      std::iota(order.begin(), order.begin() + n, 0);
      auto dist = [&](int k) {
        double d = 0.0;
        for (int j = 0; j < 6; ++j) d += std::abs(sols.q[static_cast<std::size_t>(k)][j] - q_start[arm_q[static_cast<std::size_t>(j)]]);
        return d;
      };
      std::sort(order.begin(), order.begin() + n, [&](int a, int b) { return dist(a) < dist(b); });
      for (int k = 0; k < n; ++k) {
        for (int j = 0; j < 6; ++j) q[arm_q[static_cast<std::size_t>(j)]] = sols.q[static_cast<std::size_t>(order[static_cast<std::size_t>(k)])][j];
        if (!filter || filter(q)) return true;
      }
      return false;
    }
    const NumericIkResult r = SolveIkNumeric(model, chain, X_WT, q, data, rng, options.numeric, X_WM);
    if (r.solved) ++result.ik_solutions;
    return r.solved && (!filter || filter(q));
  };

  Eigen::VectorXd q = q_start;
  if (model.num_base_q() == 0) {
    result.base_samples = 0;
    if (try_arm(q)) {
      result.found = true;
      result.q = q;
    } else {
      result.reason = "arm cannot reach the tool pose from the fixed base";
    }
    return result;
  }

  const ArmReach reach = ik != nullptr ? CalcArmReach(*ik) : CalcArmReach(model, rng);
  // Arm base in the root frame R (base entries zero, mount identity).
  Eigen::VectorXd q0 = q_start;
  q0.head<3>().setZero();
  CalcForwardKinematics(model, q0, data);
  const Eigen::Vector3d p_RC = data.X_WL[static_cast<std::size_t>(base_link)] * reach.p_BC;
  const Eigen::Vector3d p_MO = X_WM.inverse() * p_WO;  // object in the mount frame
  const double dz = p_MO.z() - p_RC.z();
  if (reach.max <= std::abs(dz)) {
    result.reason = fmt::format("object is {:.3f} m above/below the arm's reach centre, arm reaches {:.3f} m", dz, reach.max);
    return result;
  }
  const double r_max = std::sqrt(reach.max * reach.max - dz * dz);
  const double r_min = std::sqrt(std::max(0.0, reach.min * reach.min - dz * dz));
  const BaseDescription& b = model.description().base;
  for (int s = 0; s < options.max_base_samples; ++s) {
    ++result.base_samples;
    const double phi = rng.Uniform(0.0, 2.0 * M_PI);
    const double r = std::sqrt(rng.Uniform(r_min * r_min, r_max * r_max));  // uniform over the annulus area
    double yaw = phi + M_PI;  // facing the object (thesis fig. 3.2)
    if (options.allow_side_on) {
      const std::uint64_t k = rng.UniformIndex(3);
      if (k == 1) yaw += M_PI_2;
      if (k == 2) yaw -= M_PI_2;
    }
    yaw = std::remainder(yaw, 2.0 * M_PI);
    const Eigen::Vector2d c(p_MO.x() + r * std::cos(phi), p_MO.y() + r * std::sin(phi));
    const Eigen::Rotation2Dd Rz(yaw);
    const Eigen::Vector2d root = c - Rz * p_RC.head<2>();
    if (root.x() < b.x_bounds[0] || root.x() > b.x_bounds[1] || root.y() < b.y_bounds[0] ||
        root.y() > b.y_bounds[1] || yaw < b.yaw_bounds[0] || yaw > b.yaw_bounds[1]) {
      continue;
    }
    q = q_start;
    q[0] = root.x();
    q[1] = root.y();
    q[2] = yaw;
    if (try_arm(q)) {
      result.found = true;
      result.q = q;
      return result;
    }
  }
  result.reason = fmt::format("no base placement out of {} in the reachable annulus [{:.3f}, {:.3f}] m gave an "
                              "acceptable arm configuration", result.base_samples, r_min, r_max);
  return result;
}

}  // namespace imap::robot
