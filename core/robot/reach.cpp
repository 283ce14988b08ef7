#include "core/robot/reach.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <numeric>
#include <vector>

#include "core/common/check.h"

namespace imap::robot {

namespace {

/// The memo of CalcArmReachShared: a few robots per process, so a flat list.
struct ArmReachMemo {
  struct Entry {
    std::weak_ptr<const RobotModel> model;
    std::uint64_t seed = 0;
    int samples = 0;
    ArmReach reach;
  };
  std::mutex mutex;
  std::vector<Entry> entries;

  static bool SameOwner(const std::weak_ptr<const RobotModel>& a, const std::shared_ptr<const RobotModel>& b) {
    return !a.owner_before(b) && !b.owner_before(a);
  }
  const ArmReach* Find(const std::shared_ptr<const RobotModel>& model, std::uint64_t seed, int samples) const {
    for (const Entry& e : entries) {
      if (e.seed == seed && e.samples == samples && SameOwner(e.model, model)) return &e.reach;
    }
    return nullptr;
  }
};

ArmReachMemo& GetArmReachMemo() {
  static ArmReachMemo memo;
  return memo;
}

}  // namespace

ArmReach CalcArmReachShared(const std::shared_ptr<const RobotModel>& model, std::uint64_t seed, int samples) {
  IMAP_CHECK_ARG(model != nullptr, "CalcArmReachShared: model is null");
  IMAP_CHECK_ARG(samples > 0, fmt::format("CalcArmReachShared: samples must be > 0, got {}", samples));
  ArmReachMemo& memo = GetArmReachMemo();
  {
    std::lock_guard<std::mutex> lock(memo.mutex);
    if (const ArmReach* r = memo.Find(model, seed, samples)) return *r;
  }
  // Computed outside the lock (a pure function of its inputs): two threads racing on the same
  // key compute the same value, and the first stored is kept.
  Rng rng(seed);
  const ArmReach reach = CalcArmReach(*model, rng, samples);
  std::lock_guard<std::mutex> lock(memo.mutex);
  if (const ArmReach* r = memo.Find(model, seed, samples)) return *r;
  std::erase_if(memo.entries, [](const ArmReachMemo::Entry& e) { return e.model.expired(); });
  memo.entries.push_back({model, seed, samples, reach});
  return reach;
}

ArmReach CalcArmReach(const SphericalWristIk& ik) {
  ArmReach reach;
  reach.p_BC = ik.p_BS();
  reach.min = std::max(0.0, ik.min_wrist_reach() - ik.wrist_to_tool());
  reach.max = ik.max_wrist_reach() + ik.wrist_to_tool();
  return reach;
}

namespace {

/// A sphere centre within this distance of a joint axis is taken as on it [m].
constexpr double kOnAxisTolerance = 1e-9;

}  // namespace

std::vector<int> FindToolPlacedLinks(const RobotModel& model) {
  const int tool = model.GetLink(model.description().tool.link, "tool_frame.link");
  const std::vector<int> path = model.PathFromRoot(tool);  // root first, the tool link last
  auto parent_joint = [&](int l) -> const Joint& {
    return model.joints()[static_cast<std::size_t>(model.links()[static_cast<std::size_t>(l)].parent_joint)];
  };
  std::vector<int> out;
  for (int l = 0; l < model.num_links(); ++l) {
    const Link& link = model.links()[static_cast<std::size_t>(l)];
    if (link.collisions.empty()) continue;
    // Below the tool link through fixed joints only (a flange, a sensor on the palm).
    int a = l;
    while (a != tool) {
      const Link& above = model.links()[static_cast<std::size_t>(a)];
      if (above.parent_joint < 0 || parent_joint(a).type != JointType::kFixed) break;
      a = above.parent_link;
    }
    if (a == tool) {
      out.push_back(l);
      continue;
    }
    const auto on_path = std::find(path.begin(), path.end(), l);
    if (on_path == path.end()) continue;
    // An ancestor: each shape's placement relative to the tool link must not depend on the joints
    // between them. Fixed joints carry any shape; a revolute joint carries a point on its axis.
    bool placed = true;
    for (const CollisionShape& shape : link.collisions) {
      Eigen::Vector3d p = shape.X_LG.translation();  // sphere centre in the current link frame
      for (auto k = on_path + 1; k != path.end() && placed; ++k) {
        const Joint& j = parent_joint(*k);
        p = j.X_PJ.inverse() * p;  // in J, which is the child's frame rotated about the axis
        if (j.type == JointType::kFixed) continue;
        const bool revolute = j.type == JointType::kRevolute || j.type == JointType::kContinuous;
        const Eigen::Vector3d u = j.axis_J.normalized();
        placed = revolute && shape.type == ShapeType::kSphere && (p - p.dot(u) * u).norm() <= kOnAxisTolerance;
      }
      if (!placed) break;
    }
    if (placed) out.push_back(l);
  }
  return out;
}

namespace {

/// Distance from point p to the line through a with unit direction u [m].
double DistanceToLine(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& u) {
  return (p - a - (p - a).dot(u) * u).norm();
}

/// Axes of two joints meeting within this distance are taken as intersecting [m].
constexpr double kAxisMeetTolerance = 1e-7;

/// The wrist point of `chain` at the pose in `data` (after forward kinematics): the common
/// point of the axes of the chain's last revolute joints (at least two), in W; nullopt when
/// the last two axes do not meet in one point. `num_wrist` is set to how many joints meet there.
std::optional<Eigen::Vector3d> FindWristPoint(const RobotModel& model, const IkChain& chain, const RobotData& data,
                                              int& num_wrist) {
  std::vector<int> joints;  // chain joints in order, one per configuration entry
  for (int i : chain.q_indices) {
    for (int j = 0; j < model.num_joints(); ++j) {
      if (model.joints()[static_cast<std::size_t>(j)].q_index == i) joints.push_back(j);
    }
  }
  auto axis = [&](int j, Eigen::Vector3d& a, Eigen::Vector3d& u) {
    const Joint& joint = model.joints()[static_cast<std::size_t>(j)];
    if (joint.num_q != 1 || (joint.type != JointType::kRevolute && joint.type != JointType::kContinuous)) return false;
    const Eigen::Isometry3d& X_WJ = data.X_WJ[static_cast<std::size_t>(j)];
    a = X_WJ.translation();
    u = (X_WJ.linear() * joint.axis_J).normalized();
    return true;
  };
  if (joints.size() < 3) return std::nullopt;  // a wrist needs joints before it
  Eigen::Vector3d a1, u1, a2, u2;
  if (!axis(joints.back(), a2, u2) || !axis(joints[joints.size() - 2], a1, u1)) return std::nullopt;
  const Eigen::Vector3d n = u1.cross(u2);
  if (n.norm() < 1e-9) return std::nullopt;  // parallel axes meet nowhere (or everywhere)
  // Closest points of the two lines; they meet when the gap is (numerically) zero.
  const Eigen::Vector3d d = a2 - a1;
  const double t1 = d.cross(u2).dot(n) / n.squaredNorm();
  const Eigen::Vector3d p = a1 + t1 * u1;
  if (DistanceToLine(p, a2, u2) > kAxisMeetTolerance) return std::nullopt;
  num_wrist = 2;
  for (int k = static_cast<int>(joints.size()) - 3; k >= 1; --k) {  // keep at least one joint before W
    Eigen::Vector3d a, u;
    if (!axis(joints[static_cast<std::size_t>(k)], a, u) || DistanceToLine(p, a, u) > kAxisMeetTolerance) break;
    ++num_wrist;
  }
  return p;
}

}  // namespace

ArmReach CalcArmReach(const RobotModel& model, Rng& rng, int samples) {
  ArmReach reach;
  if (model.description().arm.ik == IkKind::kAnalyticSphericalWrist) return CalcArmReach(SphericalWristIk(model));
  IMAP_CHECK_ARG(samples > 0, fmt::format("CalcArmReach: samples must be > 0, got {}", samples));
  const IkChain chain = MakeArmChain(model);
  RobotData data(model);
  Eigen::VectorXd q = model.NeutralConfiguration();
  for (int i = 0; i < model.num_base_q(); ++i) q[i] = 0.0;
  reach.min = std::numeric_limits<double>::infinity();
  reach.wrist_min = std::numeric_limits<double>::infinity();
  // The reach centre C is the first arm joint's origin (the shoulder), fixed in B whatever the
  // arm joints: distances from it bound the tool far more tightly than from B's origin.
  int first_child = -1;
  for (const Joint& j : model.joints()) {
    if (!chain.q_indices.empty() && j.q_index == chain.q_indices.front()) first_child = j.child_link;
  }
  CalcForwardKinematics(model, q, data);
  {
    const Eigen::Isometry3d X_WB = data.X_WL[static_cast<std::size_t>(chain.base_link)];
    if (first_child >= 0) reach.p_BC = X_WB.inverse() * data.X_WL[static_cast<std::size_t>(first_child)].translation();
    int num_wrist = 0;
    if (const auto p_W = FindWristPoint(model, chain, data, num_wrist)) {
      const Eigen::Isometry3d X_WT = data.X_WL[static_cast<std::size_t>(chain.tip_link)] * chain.X_LT;
      reach.has_wrist = true;
      reach.p_TW = X_WT.inverse() * *p_W;
    }
  }
  for (int s = 0; s < samples; ++s) {
    for (int i : chain.q_indices) {
      const double lo = std::isfinite(model.q_lower()[i]) ? model.q_lower()[i] : -M_PI;
      const double hi = std::isfinite(model.q_upper()[i]) ? model.q_upper()[i] : M_PI;
      q[i] = rng.Uniform(lo, hi);
    }
    CalcForwardKinematics(model, q, data);
    const Eigen::Isometry3d X_BW = data.X_WL[static_cast<std::size_t>(chain.base_link)].inverse();
    const Eigen::Isometry3d X_WT = data.X_WL[static_cast<std::size_t>(chain.tip_link)] * chain.X_LT;
    const double d = (X_BW * X_WT.translation() - reach.p_BC).norm();
    reach.min = std::min(reach.min, d);
    reach.max = std::max(reach.max, d);
    if (reach.has_wrist) {
      const double w = (X_BW * (X_WT * reach.p_TW) - reach.p_BC).norm();
      reach.wrist_min = std::min(reach.wrist_min, w);
      reach.wrist_max = std::max(reach.wrist_max, w);
    }
  }
  reach.min *= 1.0 - kReachMargin;
  reach.max *= 1.0 + kReachMargin;
  if (reach.has_wrist) {
    reach.wrist_min *= 1.0 - kReachMargin;
    reach.wrist_max *= 1.0 + kReachMargin;
  } else {
    reach.wrist_min = reach.wrist_max = 0.0;
  }
  return reach;
}

namespace {

/// FindReachingConfiguration for a mobile base and a numeric arm with a wrist point W (thesis
/// 3.2.1 with W's shell as the GRZ): W is fixed by the tool pose, so the shoulder C must lie
/// on the sphere shell [wrist_min, wrist_max] around it; its intersection with C's height is
/// the annulus the base is drawn in. The base faces W within +-90 deg (side-on included), the
/// base test runs before the IK, and at most max_numeric_base_samples placements reach the IK.
ReachResult FindNumericReach(const RobotModel& model, const IkChain& chain, const ArmReach& reach,
                             const Eigen::Vector3d& p_RC, const Eigen::Isometry3d& X_WT,
                             const Eigen::VectorXd& q_start, RobotData& data, Rng& rng, const ReachOptions& options,
                             const ConfigurationFilter& filter, const Eigen::Isometry3d& X_WM) {
  ReachResult result;
  const Eigen::Vector3d p_MW = X_WM.inverse() * (X_WT * reach.p_TW);  // wrist point in the mount frame
  const double dz = p_MW.z() - p_RC.z();
  if (reach.wrist_max <= std::abs(dz)) {
    result.reason = fmt::format("wrist point is {:.3f} m above/below the arm's reach centre, its shell reaches {:.3f} m",
                                dz, reach.wrist_max);
    return result;
  }
  const double r_max = std::sqrt(reach.wrist_max * reach.wrist_max - dz * dz);
  const double r_min = std::sqrt(std::max(0.0, reach.wrist_min * reach.wrist_min - dz * dz));
  const BaseDescription& b = model.description().base;
  Eigen::VectorXd q = q_start;
  int ik_calls = 0, base_rejects = 0;
  for (int s = 0; s < options.max_base_samples && ik_calls < options.max_numeric_base_samples; ++s) {
    if (options.abandon && options.abandon()) {
      result.reason = fmt::format("search abandoned after {} base placements", result.base_samples);
      return result;
    }
    ++result.base_samples;
    const double phi = rng.Uniform(0.0, 2.0 * M_PI);
    const double r = std::sqrt(rng.Uniform(r_min * r_min, r_max * r_max));  // uniform over the annulus area
    const double turn = options.allow_side_on ? rng.Uniform(-M_PI_2, M_PI_2) : 0.0;
    const double yaw = std::remainder(phi + M_PI + turn, 2.0 * M_PI);  // facing W (thesis fig. 3.2), or turned
    const Eigen::Vector2d c(p_MW.x() + r * std::cos(phi), p_MW.y() + r * std::sin(phi));
    const Eigen::Vector2d root = c - Eigen::Rotation2Dd(yaw) * p_RC.head<2>();
    if (root.x() < b.x_bounds[0] || root.x() > b.x_bounds[1] || root.y() < b.y_bounds[0] ||
        root.y() > b.y_bounds[1] || yaw < b.yaw_bounds[0] || yaw > b.yaw_bounds[1]) {
      continue;
    }
    q = q_start;
    q[0] = root.x();
    q[1] = root.y();
    q[2] = yaw;
    if (options.base_filter && !options.base_filter(q)) {
      ++base_rejects;
      continue;
    }
    ++ik_calls;
    const NumericIkResult ik = SolveIkNumeric(model, chain, X_WT, q, data, rng, options.numeric, X_WM);
    if (!ik.solved) continue;
    ++result.ik_solutions;
    if (!filter || filter(q)) {
      result.found = true;
      result.q = q;
      return result;
    }
  }
  result.reason = fmt::format("no base placement out of {} with the shoulder in the wrist shell (annulus [{:.3f}, "
                              "{:.3f}] m; {} rejected before IK, {} IK solves, {} solutions) gave an acceptable arm "
                              "configuration",
                              result.base_samples, r_min, r_max, base_rejects, ik_calls, result.ik_solutions);
  return result;
}

}  // namespace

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

  const ArmReach reach =
      options.arm_reach ? *options.arm_reach : (ik != nullptr ? CalcArmReach(*ik) : CalcArmReach(model, rng));
  // Arm base in the root frame R (base entries zero, mount identity).
  Eigen::VectorXd q0 = q_start;
  q0.head<3>().setZero();
  CalcForwardKinematics(model, q0, data);
  const Eigen::Vector3d p_RC = data.X_WL[static_cast<std::size_t>(base_link)] * reach.p_BC;
  const BaseDescription& b = model.description().base;
  if (ik == nullptr && reach.has_wrist) return FindNumericReach(model, chain, reach, p_RC, X_WT, q_start, data, rng,
                                                                options, filter, X_WM);
  const Eigen::Vector3d p_MO = X_WM.inverse() * p_WO;  // object in the mount frame
  const double dz = p_MO.z() - p_RC.z();
  if (reach.max <= std::abs(dz)) {
    result.reason = fmt::format("object is {:.3f} m above/below the arm's reach centre, arm reaches {:.3f} m", dz, reach.max);
    return result;
  }
  const double r_max = std::sqrt(reach.max * reach.max - dz * dz);
  const double r_min = std::sqrt(std::max(0.0, reach.min * reach.min - dz * dz));
  for (int s = 0; s < options.max_base_samples; ++s) {
    if (options.abandon && options.abandon()) {
      result.reason = fmt::format("search abandoned after {} base placements", result.base_samples);
      return result;
    }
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
    if (options.base_filter && !options.base_filter(q)) continue;  // no arm solution can save it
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
