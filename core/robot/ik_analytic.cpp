#include "core/robot/ik_analytic.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/common/check.h"

namespace imap::robot {
namespace {

constexpr double kLimitTol = 1e-10;  // [rad] a solution this far outside a limit still counts
constexpr double kAcceptError = 1e-7;  // [m or rad] reject spurious branches above this

/// Rotation by theta about the axis through r with unit direction w.
Eigen::Isometry3d Exp(const Eigen::Vector3d& w, const Eigen::Vector3d& r, double theta) {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(theta, w).toRotationMatrix();
  X.translation() = r - X.linear() * r;
  return X;
}

/// Paden-Kahan subproblem 1: theta rotating p onto q about (w, r).
double Subproblem1(const Eigen::Vector3d& w, const Eigen::Vector3d& r, const Eigen::Vector3d& p,
                   const Eigen::Vector3d& q) {
  const Eigen::Vector3d u = p - r, v = q - r;
  const Eigen::Vector3d up = u - w * w.dot(u), vp = v - w * w.dot(v);
  return std::atan2(w.dot(up.cross(vp)), up.dot(vp));
}

/// Subproblem 2: exp(w1 t1) exp(w2 t2) p = q, axes meeting at r. Returns the number of
/// solutions (0, 1 or 2) written to t1[], t2[].
int Subproblem2(const Eigen::Vector3d& w1, const Eigen::Vector3d& w2, const Eigen::Vector3d& r,
                const Eigen::Vector3d& p, const Eigen::Vector3d& q, double t1[2], double t2[2]) {
  const Eigen::Vector3d u = p - r, v = q - r;
  const double c12 = w1.dot(w2);
  const double den = c12 * c12 - 1.0;
  const double alpha = (c12 * w2.dot(u) - w1.dot(v)) / den;
  const double beta = (c12 * w1.dot(v) - w2.dot(u)) / den;
  const Eigen::Vector3d w12 = w1.cross(w2);
  double gamma2 = (u.squaredNorm() - alpha * alpha - beta * beta - 2.0 * alpha * beta * c12) / w12.squaredNorm();
  const double scale = std::max(u.squaredNorm(), 1e-30);
  if (gamma2 < -1e-10 * scale) return 0;
  gamma2 = std::max(gamma2, 0.0);
  const double gamma = std::sqrt(gamma2);
  const int n = gamma > 1e-12 * std::sqrt(scale) ? 2 : 1;
  for (int k = 0; k < n; ++k) {
    const double g = k == 0 ? gamma : -gamma;
    const Eigen::Vector3d c = r + alpha * w1 + beta * w2 + g * w12;
    t2[k] = Subproblem1(w2, r, p, c);
    t1[k] = Subproblem1(w1, r, c, q);
  }
  return n;
}

/// Subproblem 3: |exp(w t) p - q| = delta about (w, r). Returns 0, 1 or 2 solutions.
int Subproblem3(const Eigen::Vector3d& w, const Eigen::Vector3d& r, const Eigen::Vector3d& p,
                const Eigen::Vector3d& q, double delta, double t[2]) {
  const Eigen::Vector3d u = p - r, v = q - r;
  const Eigen::Vector3d up = u - w * w.dot(u), vp = v - w * w.dot(v);
  const double h = w.dot(p - q);
  const double d2 = delta * delta - h * h;
  const double nu = up.norm(), nv = vp.norm();
  if (nu < 1e-12 || nv < 1e-12) return 0;
  const double t0 = std::atan2(w.dot(up.cross(vp)), up.dot(vp));
  double c = (nu * nu + nv * nv - d2) / (2.0 * nu * nv);
  if (c > 1.0 + 1e-10 || c < -1.0 - 1e-10) return 0;
  c = std::clamp(c, -1.0, 1.0);
  const double a = std::acos(c);
  t[0] = t0 - a;
  if (a < 1e-12) return 1;
  t[1] = t0 + a;
  return 2;
}

double Wrap(double a) {
  a = std::remainder(a, 2.0 * M_PI);
  return a;
}


/// max(|dp|, |R_a^T R_b - I|_F / sqrt 2), equal to the rotation angle to first order; cheap.
double FastPoseError(const Eigen::Isometry3d& A, const Eigen::Isometry3d& B) {
  const double dp = (A.translation() - B.translation()).norm();
  const double dr = (A.linear().transpose() * B.linear() - Eigen::Matrix3d::Identity()).norm() * M_SQRT1_2;
  return std::max(dp, dr);
}

}  // namespace

SphericalWristIk::SphericalWristIk(const RobotModel& model) {
  const ArmDescription& arm = model.description().arm;
  IMAP_CHECK_ARG(!arm.tip_link.empty(), fmt::format("SphericalWristIk: robot '{}' has no arm in its sidecar",
                                                    model.name()));
  base_link_ = model.GetLink(arm.base_link, "arm.base_link");
  const int tip = model.GetLink(arm.tip_link, "arm.tip_link");
  const std::string& tool_link = model.description().tool.link;
  const int tool = model.GetLink(tool_link, "tool_frame.link");
  const std::vector<int> tool_path = model.PathFromRoot(tool);
  const auto base_it = std::find(tool_path.begin(), tool_path.end(), base_link_);
  const auto tip_it = std::find(tool_path.begin(), tool_path.end(), tip);
  IMAP_CHECK_ARG(base_it != tool_path.end() && tip_it != tool_path.end() && base_it <= tip_it,
                 fmt::format("SphericalWristIk: robot '{}': tool link '{}' must be the arm tip '{}' or attached to it",
                             model.name(), tool_link, arm.tip_link));
  Eigen::Isometry3d X_BL = Eigen::Isometry3d::Identity();
  int n = 0;
  for (auto it = base_it + 1; it != tool_path.end(); ++it) {
    const Link& link = model.links()[static_cast<std::size_t>(*it)];
    const Joint& joint = model.joints()[static_cast<std::size_t>(link.parent_joint)];
    X_BL = X_BL * joint.X_PJ;
    if (joint.type == JointType::kFixed) continue;
    IMAP_CHECK_ARG(it <= tip_it, fmt::format("SphericalWristIk: robot '{}': joint '{}' moves the tool relative to the arm tip",
                                             model.name(), joint.name));
    IMAP_CHECK_ARG((joint.type == JointType::kRevolute || joint.type == JointType::kContinuous) &&
                       joint.mimic_joint < 0,
                   fmt::format("SphericalWristIk: robot '{}': arm joint '{}' must be revolute or continuous, not mimic",
                               model.name(), joint.name));
    IMAP_CHECK_ARG(n < 6, fmt::format("SphericalWristIk: robot '{}': arm has more than 6 joints", model.name()));
    w_[static_cast<std::size_t>(n)] = X_BL.linear() * joint.axis_J;
    r_[static_cast<std::size_t>(n)] = X_BL.translation();
    q_indices_[static_cast<std::size_t>(n)] = joint.q_index;
    lower_[static_cast<std::size_t>(n)] = joint.lower;
    upper_[static_cast<std::size_t>(n)] = joint.upper;
    ++n;
  }
  IMAP_CHECK_ARG(n == 6, fmt::format("SphericalWristIk: robot '{}': arm has {} joints, need 6", model.name(), n));
  X_BT0_ = X_BL * model.description().tool.X_LT;

  // Closest points of two lines; returns their distance and the midpoint.
  auto meet = [](const Eigen::Vector3d& w1, const Eigen::Vector3d& r1, const Eigen::Vector3d& w2,
                 const Eigen::Vector3d& r2, Eigen::Vector3d& mid) {
    const Eigen::Vector3d d = r2 - r1;
    const double b = w1.dot(w2), den = 1.0 - b * b;
    if (den < 1e-12) return std::numeric_limits<double>::infinity();
    const double s = (w1.dot(d) - b * w2.dot(d)) / den;
    const double t = (b * w1.dot(d) - w2.dot(d)) / den;
    const Eigen::Vector3d a = r1 + s * w1, c = r2 + t * w2;
    mid = 0.5 * (a + c);
    return (a - c).norm();
  };
  constexpr double kMeetTol = 1e-9;
  IMAP_CHECK_ARG(meet(w_[0], r_[0], w_[1], r_[1], p_S_) < kMeetTol,
                 fmt::format("SphericalWristIk: robot '{}': joint axes 1 and 2 do not intersect", model.name()));
  Eigen::Vector3d w45, w56;
  IMAP_CHECK_ARG(meet(w_[3], r_[3], w_[4], r_[4], w45) < kMeetTol && meet(w_[4], r_[4], w_[5], r_[5], w56) < kMeetTol &&
                     (w45 - w56).norm() < kMeetTol,
                 fmt::format("SphericalWristIk: robot '{}': wrist axes 4, 5, 6 do not meet in one point",
                             model.name()));
  p_W0_ = w45;
  p_axis6_ = p_W0_ + w_[5];
  const Eigen::Vector3d any = std::abs(w_[5].x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  p_off6_ = p_W0_ + w_[5].cross(any).normalized();
  wrist_to_tool_ = (X_BT0_.translation() - p_W0_).norm();
  // Reach of the wrist centre from the shoulder over the elbow range (dense sampling).
  const double lo = std::max(lower_[2], -M_PI), hi = std::min(upper_[2], M_PI);
  min_reach_ = std::numeric_limits<double>::infinity();
  max_reach_ = 0.0;
  constexpr int kSamples = 20000;
  for (int i = 0; i <= kSamples; ++i) {
    const double t = lo + (hi - lo) * i / kSamples;
    const double d = (Exp(w_[2], r_[2], t) * p_W0_ - p_S_).norm();
    min_reach_ = std::min(min_reach_, d);
    max_reach_ = std::max(max_reach_, d);
  }
}

Eigen::Isometry3d SphericalWristIk::CalcToolPose(const Vector6d& q) const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  for (std::size_t i = 0; i < 6; ++i) X = X * Exp(w_[i], r_[i], q[static_cast<Eigen::Index>(i)]);
  return X * X_BT0_;
}

int SphericalWristIk::Solve(const Eigen::Isometry3d& X_BT, IkSolutions& out) const {
  out.count = 0;
  const Eigen::Isometry3d G = X_BT * X_BT0_.inverse();
  const Eigen::Vector3d p_W = G * p_W0_;
  double t3[2];
  const int n3 = Subproblem3(w_[2], r_[2], p_W0_, p_S_, (p_W - p_S_).norm(), t3);
  for (int i3 = 0; i3 < n3; ++i3) {
    const Eigen::Isometry3d E3 = Exp(w_[2], r_[2], t3[i3]);
    double t1[2], t2[2];
    const int n12 = Subproblem2(w_[0], w_[1], p_S_, E3 * p_W0_, p_W, t1, t2);
    for (int i12 = 0; i12 < n12; ++i12) {
      const Eigen::Isometry3d E123 = Exp(w_[0], r_[0], t1[i12]) * Exp(w_[1], r_[1], t2[i12]) * E3;
      const Eigen::Isometry3d G1 = E123.inverse() * G;
      double t4[2], t5[2];
      const int n45 = Subproblem2(w_[3], w_[4], p_W0_, p_axis6_, G1 * p_axis6_, t4, t5);
      for (int i45 = 0; i45 < n45; ++i45) {
        const Eigen::Isometry3d E45 = Exp(w_[3], r_[3], t4[i45]) * Exp(w_[4], r_[4], t5[i45]);
        const double t6 = Subproblem1(w_[5], r_[5], p_off6_, E45.inverse() * G1 * p_off6_);
        Vector6d q;
        q << Wrap(t1[i12]), Wrap(t2[i12]), Wrap(t3[i3]), Wrap(t4[i45]), Wrap(t5[i45]), Wrap(t6);
        // Reject spurious branches (tolerance clamps near the workspace boundary): the chain
        // product re-uses E123 and E45, one more exponential.
        if (FastPoseError(E123 * E45 * Exp(w_[5], r_[5], t6) * X_BT0_, X_BT) > kAcceptError) continue;
        // Aliases q + 2 pi k within limits, every combination.
        std::array<std::array<double, 5>, 6> alias{};
        std::array<int, 6> na{};
        for (std::size_t j = 0; j < 6; ++j) {
          const double v = q[static_cast<Eigen::Index>(j)];
          for (int k = -2; k <= 2; ++k) {
            const double a = v + 2.0 * M_PI * k;
            if (k != 0 && !(std::isfinite(lower_[j]) && std::isfinite(upper_[j]))) continue;
            if (a >= lower_[j] - kLimitTol && a <= upper_[j] + kLimitTol) alias[j][static_cast<std::size_t>(na[j]++)] = a;
          }
        }
        int total = 1;
        for (int c : na) total *= c;
        for (int combo = 0; combo < total; ++combo) {
          Vector6d s;
          int rest = combo;
          for (std::size_t j = 0; j < 6; ++j) {
            s[static_cast<Eigen::Index>(j)] = alias[j][static_cast<std::size_t>(rest % na[j])];
            rest /= na[j];
          }
          bool dup = false;
          for (int k = 0; k < out.count && !dup; ++k) dup = (out.q[static_cast<std::size_t>(k)] - s).cwiseAbs().maxCoeff() < 1e-9;
          if (!dup && out.count < IkSolutions::kMaxSolutions) out.q[static_cast<std::size_t>(out.count++)] = s;
        }
      }
    }
  }
  return out.count;
}

}  // namespace imap::robot
