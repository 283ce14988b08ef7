#include "core/robot/robot_model.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/common/check.h"

namespace imap::robot {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// FNV-1a, 64 bit.
class Hasher {
 public:
  void Bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h_ ^= p[i];
      h_ *= 0x100000001b3ULL;
    }
  }
  void Str(const std::string& s) { Bytes(s.data(), s.size()); Int(static_cast<long long>(s.size())); }
  void Int(long long v) { Bytes(&v, sizeof v); }
  void Dbl(double v) {
    if (v == 0.0) v = 0.0;  // -0 == +0
    Bytes(&v, sizeof v);
  }
  void Pose(const Eigen::Isometry3d& X) {
    for (int i = 0; i < 12; ++i) Dbl(X.matrix().data()[i]);
  }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};

}  // namespace

const char* JointTypeName(JointType type) {
  switch (type) {
    case JointType::kFixed: return "fixed";
    case JointType::kRevolute: return "revolute";
    case JointType::kContinuous: return "continuous";
    case JointType::kPrismatic: return "prismatic";
    case JointType::kPlanar: return "planar";
    case JointType::kFloating: return "floating";
  }
  return "?";
}

const char* EndEffectorTypeName(const EndEffectorParams& params) {
  switch (params.index()) {
    case 0: return "gripper3";
    case 1: return "barrett";
    default: return "human_hand";
  }
}

RobotModel::RobotModel(std::string name, std::vector<Link> links, std::vector<Joint> joints,
                       RobotDescription description)
    : name_(std::move(name)),
      links_(std::move(links)),
      joints_(std::move(joints)),
      description_(std::move(description)) {
  IMAP_CHECK_ARG(!links_.empty(), fmt::format("robot '{}': no links", name_));
  IMAP_CHECK_ARG(joints_.size() + 1 == links_.size(),
                 fmt::format("robot '{}': {} links need {} joints, got {}", name_, links_.size(),
                             links_.size() - 1, joints_.size()));
  for (int l = 0; l < num_links(); ++l) {
    const Link& link = links_[static_cast<std::size_t>(l)];
    IMAP_CHECK_ARG(link_index_.emplace(link.name, l).second,
                   fmt::format("robot '{}': duplicate link '{}'", name_, link.name));
  }
  std::vector<double> lo, hi;
  if (description_.base.type != BaseType::kFixed) {
    const BaseDescription& b = description_.base;
    q_names_ = {"base_x", "base_y", "base_yaw"};
    lo = {b.x_bounds[0], b.y_bounds[0], b.yaw_bounds[0]};
    hi = {b.x_bounds[1], b.y_bounds[1], b.yaw_bounds[1]};
    for (int i = 0; i < 3; ++i) {
      IMAP_CHECK_ARG(lo[static_cast<std::size_t>(i)] <= hi[static_cast<std::size_t>(i)],
                     fmt::format("robot '{}': base bound {} has lower > upper", name_, q_names_[static_cast<std::size_t>(i)]));
    }
  }
  for (int j = 0; j < num_joints(); ++j) {
    Joint& joint = joints_[static_cast<std::size_t>(j)];
    IMAP_CHECK_ARG(joint.child_link == j + 1,
                   fmt::format("robot '{}': joint '{}' must have child link {}, has {}", name_,
                               joint.name, j + 1, joint.child_link));
    IMAP_CHECK_ARG(joint.parent_link >= 0 && joint.parent_link < joint.child_link,
                   fmt::format("robot '{}': joint '{}' parent link {} is not before its child",
                               name_, joint.name, joint.parent_link));
    IMAP_CHECK_ARG(joint_index_.emplace(joint.name, j).second,
                   fmt::format("robot '{}': duplicate joint '{}'", name_, joint.name));
    Link& child = links_[static_cast<std::size_t>(joint.child_link)];
    child.parent_joint = j;
    child.parent_link = joint.parent_link;
    if (joint.type != JointType::kFixed) {
      IMAP_CHECK_ARG(std::abs(joint.axis_J.norm() - 1.0) < 1e-9,
                     fmt::format("robot '{}': joint '{}' axis is not a unit vector", name_, joint.name));
    }
    if (joint.type == JointType::kFixed || joint.mimic_joint >= 0) {
      joint.q_index = -1;
      joint.num_q = 0;
      continue;
    }
    joint.q_index = static_cast<int>(q_names_.size());
    switch (joint.type) {
      case JointType::kRevolute:
      case JointType::kPrismatic:
        IMAP_CHECK_ARG(joint.lower <= joint.upper,
                       fmt::format("robot '{}': joint '{}' has lower limit {} > upper {}", name_,
                                   joint.name, joint.lower, joint.upper));
        joint.num_q = 1;
        q_names_.push_back(joint.name);
        lo.push_back(joint.lower);
        hi.push_back(joint.upper);
        break;
      case JointType::kContinuous:
        joint.num_q = 1;
        joint.lower = -kInf;
        joint.upper = kInf;
        q_names_.push_back(joint.name);
        lo.push_back(-kInf);
        hi.push_back(kInf);
        break;
      case JointType::kPlanar:
        joint.num_q = 3;
        for (const char* s : {"/x", "/y", "/yaw"}) q_names_.push_back(joint.name + s);
        lo.insert(lo.end(), {-kInf, -kInf, -kInf});
        hi.insert(hi.end(), {kInf, kInf, kInf});
        break;
      case JointType::kFloating:
        joint.num_q = 6;
        for (const char* s : {"/x", "/y", "/z", "/roll", "/pitch", "/yaw"}) q_names_.push_back(joint.name + s);
        lo.insert(lo.end(), 6, -kInf);
        hi.insert(hi.end(), 6, kInf);
        break;
      case JointType::kFixed:
        break;
    }
  }
  // Resolve mimic chains to a configuration entry.
  for (Joint& joint : joints_) {
    if (joint.mimic_joint < 0 || joint.type == JointType::kFixed) continue;
    double m = joint.mimic_multiplier, o = joint.mimic_offset;
    int src = joint.mimic_joint;
    for (int hops = 0;; ++hops) {
      IMAP_CHECK_ARG(src >= 0 && src < num_joints() && hops < num_joints(),
                     fmt::format("robot '{}': mimic joint '{}' has no actuated source (cycle or bad index)",
                                 name_, joint.name));
      const Joint& s = joints_[static_cast<std::size_t>(src)];
      IMAP_CHECK_ARG(s.type == JointType::kRevolute || s.type == JointType::kContinuous ||
                         s.type == JointType::kPrismatic,
                     fmt::format("robot '{}': mimic joint '{}' follows '{}' of type {}", name_,
                                 joint.name, s.name, JointTypeName(s.type)));
      if (s.mimic_joint < 0) {
        joint.mimic_q_index = s.q_index;
        break;
      }
      o = m * s.mimic_offset + o;
      m = m * s.mimic_multiplier;
      if (s.mimic_q_index >= 0) {  // already resolved: its factors are composed
        joint.mimic_q_index = s.mimic_q_index;
        break;
      }
      src = s.mimic_joint;
    }
    joint.mimic_multiplier = m;
    joint.mimic_offset = o;
  }
  q_lower_ = Eigen::Map<const Eigen::VectorXd>(lo.data(), static_cast<Eigen::Index>(lo.size()));
  q_upper_ = Eigen::Map<const Eigen::VectorXd>(hi.data(), static_cast<Eigen::Index>(hi.size()));
  for (int i = 0; i < num_q(); ++i) q_index_.emplace(q_names_[static_cast<std::size_t>(i)], i);

  // Sidecar names must exist.
  if (!description_.arm.base_link.empty() || !description_.arm.tip_link.empty()) {
    const int base = GetLink(description_.arm.base_link, "sidecar arm.base_link");
    const int tip = GetLink(description_.arm.tip_link, "sidecar arm.tip_link");
    const std::vector<int> path = PathFromRoot(tip);
    IMAP_CHECK_ARG(std::find(path.begin(), path.end(), base) != path.end(),
                   fmt::format("robot '{}': sidecar arm.base_link '{}' is not an ancestor of tip_link '{}'",
                               name_, description_.arm.base_link, description_.arm.tip_link));
    if (description_.tool.link.empty()) description_.tool.link = description_.arm.tip_link;
  }
  if (!description_.tool.link.empty()) GetLink(description_.tool.link, "sidecar tool_frame.link");
  for (const std::string& l : description_.end_effector.links) GetLink(l, "sidecar end_effector.links");
  for (const auto& [a, b] : description_.disabled_collisions) {
    GetLink(a, "sidecar disabled_collisions");
    GetLink(b, "sidecar disabled_collisions");
  }
  for (const auto& [a, b] : description_.srdf_disabled_collisions) {
    GetLink(a, "SRDF disable_collisions");
    GetLink(b, "SRDF disable_collisions");
  }
  open_hand_ = ResolvePosture(description_.end_effector.open, "end_effector.open");
  closed_hand_ = ResolvePosture(description_.end_effector.closed, "end_effector.closed");
  for (const std::string& passive : description_.passive_joints) {
    const auto it = joint_index_.find(passive);
    IMAP_CHECK_ARG(it != joint_index_.end(),
                   fmt::format("robot '{}': passive joint '{}' is not in the URDF", name_, passive));
    const Joint& joint = joints_[static_cast<std::size_t>(it->second)];
    for (int k = 0; k < joint.num_q; ++k) passive_q_.push_back(joint.q_index + k);
  }
  std::sort(passive_q_.begin(), passive_q_.end());
  passive_q_.erase(std::unique(passive_q_.begin(), passive_q_.end()), passive_q_.end());

  Hasher h;
  h.Str(name_);
  h.Int(static_cast<int>(description_.base.type));
  for (const Link& link : links_) {
    h.Str(link.name);
    for (const CollisionShape& s : link.collisions) {
      h.Int(static_cast<int>(s.type));
      for (int i = 0; i < 3; ++i) h.Dbl(s.size[i]);
      h.Pose(s.X_LG);
      if (s.mesh) {
        h.Int(s.mesh->num_vertices());
        for (const Eigen::Vector3d& v : s.mesh->vertices) {
          for (int i = 0; i < 3; ++i) h.Dbl(v[i]);
        }
        h.Int(s.mesh->num_triangles());
      }
    }
  }
  for (const Joint& joint : joints_) {
    h.Str(joint.name);
    h.Int(static_cast<int>(joint.type));
    h.Int(joint.parent_link);
    h.Pose(joint.X_PJ);
    for (int i = 0; i < 3; ++i) h.Dbl(joint.axis_J[i]);
    h.Dbl(joint.lower);
    h.Dbl(joint.upper);
    h.Int(joint.mimic_q_index);
    h.Dbl(joint.mimic_multiplier);
    h.Dbl(joint.mimic_offset);
  }
  for (const auto& [a, b] : description_.disabled_collisions) {
    h.Str(a);
    h.Str(b);
  }
  for (const auto& [a, b] : description_.srdf_disabled_collisions) {
    h.Str(a);
    h.Str(b);
  }
  hash_ = h.value();
}

std::vector<std::pair<int, double>> RobotModel::ResolvePosture(const JointPosture& posture,
                                                               const std::string& what) const {
  std::vector<std::pair<int, double>> out;
  std::vector<int> tool_q;
  if (!description_.tool.link.empty()) tool_q = QIndicesMoving(GetLink(description_.tool.link, "tool link"));
  const std::unordered_map<std::string, double> given(posture.begin(), posture.end());
  std::unordered_map<int, int> joint_of_q;  // configuration index -> its single-valued joint
  for (int j = 0; j < num_joints(); ++j) {
    if (joints_[static_cast<std::size_t>(j)].num_q == 1) joint_of_q.emplace(joints_[static_cast<std::size_t>(j)].q_index, j);
  }
  for (const auto& [name, value] : posture) {
    const auto it = joint_index_.find(name);
    IMAP_CHECK_ARG(it != joint_index_.end(), fmt::format("robot '{}': {}: joint '{}' is not in the URDF", name_, what, name));
    const Joint& joint = joints_[static_cast<std::size_t>(it->second)];
    IMAP_CHECK_ARG(std::isfinite(value), fmt::format("robot '{}': {}: joint '{}' value must be finite", name_, what, name));
    if (joint.mimic_joint >= 0) {
      // Its value follows from the source's: it must agree when the source is given too.
      const auto src_it = joint_of_q.find(joint.mimic_q_index);
      const int src = src_it == joint_of_q.end() ? -1 : src_it->second;
      const auto vs_it = src >= 0 ? given.find(joints_[static_cast<std::size_t>(src)].name) : given.end();
      const std::optional<double> vs = vs_it == given.end() ? std::nullopt : std::optional<double>(vs_it->second);
      if (vs) {
        const double expected = joint.mimic_multiplier * *vs + joint.mimic_offset;
        IMAP_CHECK_ARG(std::abs(expected - value) <= 1e-9,
                       fmt::format("robot '{}': {}: mimic joint '{}' = {} disagrees with its source '{}' = {} (gives {})",
                                   name_, what, name, value, joints_[static_cast<std::size_t>(src)].name, *vs,
                                   expected));
      }
      continue;
    }
    IMAP_CHECK_ARG(joint.num_q == 1, fmt::format("robot '{}': {}: joint '{}' is {}, a posture sets single-valued "
                                                 "joints only", name_, what, name, JointTypeName(joint.type)));
    const int i = joint.q_index;
    IMAP_CHECK_ARG(value >= q_lower_[i] - 1e-9 && value <= q_upper_[i] + 1e-9,
                   fmt::format("robot '{}': {}: joint '{}' = {} is outside its limits [{}, {}]", name_, what, name, value,
                               q_lower_[i], q_upper_[i]));
    IMAP_CHECK_ARG(std::find(tool_q.begin(), tool_q.end(), i) == tool_q.end(),
                   fmt::format("robot '{}': {}: joint '{}' moves the tool link '{}' (a posture sets hand joints only)",
                               name_, what, name, description_.tool.link));
    out.emplace_back(i, std::clamp(value, q_lower_[i], q_upper_[i]));
  }
  std::sort(out.begin(), out.end());
  return out;
}

void ApplyPosture(const std::vector<std::pair<int, double>>& posture, Eigen::VectorXd& q) {
  for (const auto& [i, v] : posture) {
    IMAP_CHECK_ARG(i >= 0 && i < q.size(), fmt::format("ApplyPosture: entry {} out of range [0, {})", i, q.size()));
    q[i] = v;
  }
}

bool HasPosture(const std::vector<std::pair<int, double>>& posture, const Eigen::VectorXd& q, double tol) {
  for (const auto& [i, v] : posture) {
    if (i < 0 || i >= q.size() || !(std::abs(q[i] - v) <= tol)) return false;
  }
  return true;
}

Eigen::VectorXd RobotModel::NeutralConfiguration() const {
  return Eigen::VectorXd::Zero(num_q()).cwiseMax(q_lower_).cwiseMin(q_upper_);
}

std::optional<int> RobotModel::FindLink(const std::string& link_name) const {
  const auto it = link_index_.find(link_name);
  if (it == link_index_.end()) return std::nullopt;
  return it->second;
}

std::optional<int> RobotModel::FindJoint(const std::string& joint_name) const {
  const auto it = joint_index_.find(joint_name);
  if (it == joint_index_.end()) return std::nullopt;
  return it->second;
}

std::optional<int> RobotModel::FindQ(const std::string& q_entry_name) const {
  const auto it = q_index_.find(q_entry_name);
  if (it == q_index_.end()) return std::nullopt;
  return it->second;
}

int RobotModel::GetLink(const std::string& link_name, const std::string& what) const {
  const std::optional<int> l = FindLink(link_name);
  IMAP_CHECK_ARG(l.has_value(),
                 fmt::format("robot '{}': {}: no link named '{}'", name_, what, link_name));
  return *l;
}

std::vector<int> RobotModel::PathFromRoot(int link) const {
  IMAP_CHECK_ARG(link >= 0 && link < num_links(),
                 fmt::format("robot '{}': link index {} out of range [0, {})", name_, link, num_links()));
  std::vector<int> path;
  for (int l = link; l >= 0; l = links_[static_cast<std::size_t>(l)].parent_link) path.push_back(l);
  std::reverse(path.begin(), path.end());
  return path;
}

std::vector<int> RobotModel::QIndicesMoving(int link) const {
  std::vector<int> out;
  for (int i = 0; i < num_base_q(); ++i) out.push_back(i);
  for (int l : PathFromRoot(link)) {
    const int j = links_[static_cast<std::size_t>(l)].parent_joint;
    if (j < 0) continue;
    const Joint& joint = joints_[static_cast<std::size_t>(j)];
    for (int k = 0; k < joint.num_q; ++k) out.push_back(joint.q_index + k);
    if (joint.mimic_q_index >= 0) out.push_back(joint.mimic_q_index);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

void RobotModel::CheckConfiguration(const Eigen::VectorXd& q, const std::string& what) const {
  IMAP_CHECK_ARG(q.size() == num_q(), fmt::format("{}: robot '{}' configuration must have {} entries, got {}",
                                                  what, name_, num_q(), q.size()));
  for (int i = 0; i < num_q(); ++i) {
    IMAP_CHECK_ARG(std::isfinite(q[i]), fmt::format("{}: robot '{}' configuration entry '{}' is not finite",
                                                    what, name_, q_name(i)));
  }
}

bool RobotModel::WithinLimits(const Eigen::VectorXd& q, double tol) const {
  if (q.size() != num_q()) return false;
  for (int i = 0; i < num_q(); ++i) {
    if (q[i] < q_lower_[i] - tol || q[i] > q_upper_[i] + tol) return false;
  }
  return true;
}

Eigen::VectorXd ConfigurationFromNamed(const RobotModel& model, const std::vector<std::pair<std::string, double>>& named,
                                       const Eigen::VectorXd* defaults) {
  Eigen::VectorXd q = defaults != nullptr ? *defaults : model.NeutralConfiguration();
  model.CheckConfiguration(q, "ConfigurationFromNamed defaults");
  for (const auto& [name, value] : named) {
    const std::optional<int> i = model.FindQ(name);
    IMAP_CHECK_ARG(i.has_value(), fmt::format("robot '{}' has no configuration entry '{}'", model.name(), name));
    IMAP_CHECK_ARG(std::isfinite(value) && value >= model.q_lower()[*i] && value <= model.q_upper()[*i],
                   fmt::format("robot '{}' entry '{}' = {} is outside [{}, {}]", model.name(), name, value,
                               model.q_lower()[*i], model.q_upper()[*i]));
    q[*i] = value;
  }
  return q;
}

std::vector<std::pair<std::string, double>> NamedConfiguration(const RobotModel& model, const Eigen::VectorXd& q) {
  model.CheckConfiguration(q, "NamedConfiguration");
  std::vector<std::pair<std::string, double>> out;
  for (int i = 0; i < model.num_q(); ++i) out.emplace_back(model.q_name(i), q[i]);
  return out;
}

}  // namespace imap::robot
