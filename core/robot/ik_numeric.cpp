#include "core/robot/ik_numeric.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/common/check.h"

namespace imap::robot {
namespace {

using ChainMatrix = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, kMaxChainDof>;
using ChainVector = Eigen::Matrix<double, Eigen::Dynamic, 1, 0, kMaxChainDof, 1>;

/// Pose error [dp; dw] in W taking the current frame to the target (dw = log(R_t R_c^T)).
Eigen::Matrix<double, 6, 1> PoseErrorVector(const Eigen::Isometry3d& X_cur, const Eigen::Isometry3d& X_tgt) {
  Eigen::Matrix<double, 6, 1> e;
  e.head<3>() = X_tgt.translation() - X_cur.translation();
  const Eigen::AngleAxisd aa(X_tgt.linear() * X_cur.linear().transpose());
  e.tail<3>() = aa.axis() * aa.angle();
  return e;
}

double Sample(Rng& rng, double lo, double hi) {
  if (!std::isfinite(lo)) lo = -M_PI;
  if (!std::isfinite(hi)) hi = M_PI;
  return rng.Uniform(lo, hi);
}

}  // namespace

IkChain MakeChain(const RobotModel& model, const std::string& base_link, const std::string& tip_link,
                  const Eigen::Isometry3d& X_LT) {
  IkChain chain;
  chain.base_link = model.GetLink(base_link, "IK chain base");
  chain.tip_link = model.GetLink(tip_link, "IK chain tip");
  chain.X_LT = X_LT;
  const std::vector<int> path = model.PathFromRoot(chain.tip_link);
  const auto it = std::find(path.begin(), path.end(), chain.base_link);
  IMAP_CHECK_ARG(it != path.end(), fmt::format("IK chain: robot '{}': '{}' is not an ancestor of '{}'",
                                               model.name(), base_link, tip_link));
  for (auto l = it + 1; l != path.end(); ++l) {
    const Joint& joint = model.joints()[static_cast<std::size_t>(model.links()[static_cast<std::size_t>(*l)].parent_joint)];
    for (int k = 0; k < joint.num_q; ++k) chain.q_indices.push_back(joint.q_index + k);
    if (joint.mimic_q_index >= 0) chain.q_indices.push_back(joint.mimic_q_index);
  }
  std::sort(chain.q_indices.begin(), chain.q_indices.end());
  chain.q_indices.erase(std::unique(chain.q_indices.begin(), chain.q_indices.end()), chain.q_indices.end());
  IMAP_CHECK_ARG(!chain.q_indices.empty() && static_cast<int>(chain.q_indices.size()) <= kMaxChainDof,
                 fmt::format("IK chain: robot '{}' chain '{}' -> '{}' moves {} entries, need 1..{}", model.name(),
                             base_link, tip_link, chain.q_indices.size(), kMaxChainDof));
  return chain;
}

IkChain MakeArmChain(const RobotModel& model) {
  const RobotDescription& d = model.description();
  IMAP_CHECK_ARG(!d.arm.tip_link.empty(), fmt::format("robot '{}' has no arm in its sidecar", model.name()));
  // The tool frame lives on tool.link; MakeChain needs the tip to carry it.
  return MakeChain(model, d.arm.base_link, d.tool.link, d.tool.X_LT);
}

NumericIkResult SolveIkNumeric(const RobotModel& model, const IkChain& chain, const Eigen::Isometry3d& X_WT,
                               Eigen::VectorXd& q, RobotData& data, Rng& rng, const NumericIkOptions& options,
                               const Eigen::Isometry3d& X_WM) {
  model.CheckConfiguration(q, "SolveIkNumeric seed");
  IMAP_CHECK_ARG(options.max_iterations > 0 && options.max_restarts >= 0 && options.damping >= 0.0 &&
                     options.stall_iterations >= 0 && options.stall_ratio > 0.0 && options.stall_ratio <= 1.0,
                 "SolveIkNumeric: options need max_iterations > 0, max_restarts >= 0, damping >= 0, "
                 "stall_iterations >= 0, stall_ratio in (0, 1]");
  const int n = static_cast<int>(chain.q_indices.size());
  const Eigen::VectorXd& lo = model.q_lower();
  const Eigen::VectorXd& hi = model.q_upper();
  NumericIkResult result;
  ChainVector best(n);
  for (int k = 0; k < n; ++k) best[k] = q[chain.q_indices[static_cast<std::size_t>(k)]];
  double best_cost = std::numeric_limits<double>::infinity();
  ChainMatrix J(6, n);
  const Eigen::Vector3d p_LT = chain.X_LT.translation();
  for (int start = 0; start <= options.max_restarts; ++start) {
    ++result.starts;
    if (start > 0) {
      for (int k = 0; k < n; ++k) {
        const int i = chain.q_indices[static_cast<std::size_t>(k)];
        q[i] = Sample(rng, lo[i], hi[i]);
      }
    }
    for (int k = 0; k < n; ++k) {
      const int i = chain.q_indices[static_cast<std::size_t>(k)];
      q[i] = std::clamp(q[i], lo[i], hi[i]);
    }
    double lambda = options.damping;
    double prev = std::numeric_limits<double>::infinity();
    double start_best = std::numeric_limits<double>::infinity();
    int stalled = 0;
    for (int it = 0; it < options.max_iterations; ++it) {
      ++result.iterations;
      CalcForwardKinematics(model, q, data, X_WM);
      const Eigen::Isometry3d X_WTc = data.X_WL[static_cast<std::size_t>(chain.tip_link)] * chain.X_LT;
      const Eigen::Matrix<double, 6, 1> e = PoseErrorVector(X_WTc, X_WT);
      const double ep = e.head<3>().norm(), er = e.tail<3>().norm();
      const double cost = ep + er;
      if (cost < best_cost) {
        best_cost = cost;
        for (int k = 0; k < n; ++k) best[k] = q[chain.q_indices[static_cast<std::size_t>(k)]];
        result.position_error = ep;
        result.orientation_error = er;
      }
      if (ep <= options.position_tolerance && er <= options.orientation_tolerance) {
        result.solved = true;
        break;
      }
      if (cost < options.stall_ratio * start_best) {
        start_best = cost;
        stalled = 0;
      } else if (options.stall_iterations > 0 && ++stalled >= options.stall_iterations) {
        break;
      }
      // Adapt the damping: shrink on progress, grow on stagnation (Levenberg-Marquardt style).
      lambda = cost < prev ? std::max(lambda * 0.5, 1e-9) : std::min(lambda * 4.0, 1.0);
      prev = cost;
      CalcJacobian(model, data, chain.tip_link, p_LT, data.jacobian);
      for (int k = 0; k < n; ++k) J.col(k) = data.jacobian.col(chain.q_indices[static_cast<std::size_t>(k)]);
      const Eigen::Matrix<double, 6, 6> A = J * J.transpose() + lambda * lambda * Eigen::Matrix<double, 6, 6>::Identity();
      const Eigen::Matrix<double, 6, 1> y = A.ldlt().solve(e);
      ChainVector dq = ChainVector::Zero(n);
      dq.noalias() += J.transpose() * y;
      const double m = dq.cwiseAbs().maxCoeff();
      if (m > options.max_step) dq *= options.max_step / m;
      for (int k = 0; k < n; ++k) {
        const int i = chain.q_indices[static_cast<std::size_t>(k)];
        q[i] = std::clamp(q[i] + dq[k], lo[i], hi[i]);
      }
    }
    if (result.solved) break;
  }
  for (int k = 0; k < n; ++k) q[chain.q_indices[static_cast<std::size_t>(k)]] = best[k];
  return result;
}

}  // namespace imap::robot
