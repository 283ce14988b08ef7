#pragma once
/// @file
/// Immutable robot description: the URDF kinematic tree flattened into arrays in
/// topological order, link collision geometry, and what URDF lacks (the sidecar,
/// robot_description.h): arm chain, end-effector, tool frame, mobile base.
///
/// Configuration layout (Eigen::VectorXd, size num_q()):
///   [ base DOFs (x [m], y [m], yaw [rad]) if the base is mobile ]
///   [ one entry per actuated URDF joint, in topological order: revolute/continuous
///     [rad], prismatic [m], planar 3 (x, y, yaw), floating 6 (x, y, z, roll, pitch, yaw) ]
/// Fixed and mimic joints take no entry. The wire uses names: q_name(i) / FindQ(name).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "core/geometry/mesh.h"
#include "core/robot/robot_description.h"

namespace imap::robot {

/// URDF joint types (planar and floating are for bases).
enum class JointType { kFixed, kRevolute, kContinuous, kPrismatic, kPlanar, kFloating };

/// Name of a joint type as in URDF ("revolute", ...).
const char* JointTypeName(JointType type);

/// Kind of a collision primitive.
enum class ShapeType { kBox, kCylinder, kSphere, kMesh };

/// One collision element of a link, in the link frame L.
struct CollisionShape {
  ShapeType type = ShapeType::kBox;
  /// kBox: full extents (x, y, z) [m]; kCylinder: (radius, length along z, 0) [m];
  /// kSphere: (radius, 0, 0) [m]; kMesh: scale (x, y, z) as given in the URDF.
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  /// kMesh only: the loaded mesh (already scaled), in the shape frame G.
  std::shared_ptr<const geometry::Mesh> mesh;
  /// kMesh only: the resolved file the mesh came from.
  std::string mesh_file;
  /// Pose of the shape frame G in the link frame L.
  Eigen::Isometry3d X_LG = Eigen::Isometry3d::Identity();
};

/// A rigid body of the tree.
struct Link {
  std::string name;
  /// Index into joints() of the joint whose child this link is; -1 for the root.
  int parent_joint = -1;
  /// Index of the parent link; -1 for the root.
  int parent_link = -1;
  std::vector<CollisionShape> collisions;
};

/// A joint of the tree. Joint j's child is link j + 1 (links are in topological order).
struct Joint {
  std::string name;
  JointType type = JointType::kFixed;
  int parent_link = -1;
  int child_link = -1;
  /// Pose of the joint frame J in the parent link frame P (URDF <origin>); at q = 0
  /// the child link frame coincides with J.
  Eigen::Isometry3d X_PJ = Eigen::Isometry3d::Identity();
  /// Unit axis in J (revolute, continuous, prismatic; planar: plane normal).
  Eigen::Vector3d axis_J = Eigen::Vector3d::UnitZ();
  /// First configuration index, or -1 (fixed, mimic).
  int q_index = -1;
  /// Number of configuration entries (0 for fixed and mimic joints).
  int num_q = 0;
  /// Mimic (URDF <mimic>): value = multiplier * value(mimic_joint) + offset. The model
  /// resolves chains of mimics to the configuration entry mimic_q_index, composing
  /// multiplier and offset (single-DOF joints only).
  int mimic_joint = -1;
  int mimic_q_index = -1;
  double mimic_multiplier = 1.0;
  double mimic_offset = 0.0;
  /// Position limits [rad or m]; +-inf for continuous joints.
  double lower = 0.0;
  double upper = 0.0;
};

/// Immutable robot model, shared read-only between threads (std::shared_ptr<const RobotModel>).
class RobotModel {
 public:
  /// Builds the model from flattened arrays (links topologically sorted, joints[j].child_link
  /// == j + 1) and the sidecar. Checks the invariants and the sidecar's link and joint names,
  /// and resolves the open / closed postures (each joint must exist, be single-valued, lie
  /// within its limits, not move the tool link, and a mimic joint's value must agree with its
  /// source's within 1e-9) and the passive joints; throws imap::InvalidArgument naming the
  /// offender. Usually called by LoadRobot (robot_loader.h).
  RobotModel(std::string name, std::vector<Link> links, std::vector<Joint> joints,
             RobotDescription description);

  /// Robot name (URDF <robot name> or the sidecar's "name").
  const std::string& name() const { return name_; }
  const std::vector<Link>& links() const { return links_; }
  const std::vector<Joint>& joints() const { return joints_; }
  int num_links() const { return static_cast<int>(links_.size()); }
  int num_joints() const { return static_cast<int>(joints_.size()); }
  /// Size of a configuration vector.
  int num_q() const { return static_cast<int>(q_names_.size()); }
  /// Number of leading base entries in a configuration (0 or 3).
  int num_base_q() const { return description_.base.type == BaseType::kFixed ? 0 : 3; }
  const RobotDescription& description() const { return description_; }

  /// Name of configuration entry i ("base_x", "base_y", "base_yaw", joint names,
  /// "<joint>/x" etc. for planar and floating joints).
  const std::string& q_name(int i) const { return q_names_.at(static_cast<std::size_t>(i)); }
  const std::vector<std::string>& q_names() const { return q_names_; }
  /// Lower / upper bound of every configuration entry (+-inf where unbounded).
  const Eigen::VectorXd& q_lower() const { return q_lower_; }
  const Eigen::VectorXd& q_upper() const { return q_upper_; }
  /// Configuration with every entry at 0 clamped into its bounds.
  Eigen::VectorXd NeutralConfiguration() const;

  /// Index of link / joint / configuration entry by name, or nullopt.
  std::optional<int> FindLink(const std::string& link_name) const;
  std::optional<int> FindJoint(const std::string& joint_name) const;
  std::optional<int> FindQ(const std::string& q_entry_name) const;
  /// As FindLink but throws imap::InvalidArgument naming `what` and the name.
  int GetLink(const std::string& link_name, const std::string& what) const;

  /// Link indices from the root to `link` inclusive (root first).
  std::vector<int> PathFromRoot(int link) const;
  /// Configuration indices that move `link` (base entries and every joint entry on its path,
  /// mimic sources included), ascending.
  std::vector<int> QIndicesMoving(int link) const;

  /// Checks that q has size num_q() and finite entries; throws imap::InvalidArgument naming `what`.
  void CheckConfiguration(const Eigen::VectorXd& q, const std::string& what) const;
  /// True when every entry is within its bounds (tolerance `tol`).
  bool WithinLimits(const Eigen::VectorXd& q, double tol = 1e-12) const;

  /// The end-effector's open posture (sidecar or SRDF group state): (configuration index,
  /// value) for each actuated joint it sets, ascending; empty when none is given.
  const std::vector<std::pair<int, double>>& open_hand() const { return open_hand_; }
  /// The closed posture, as open_hand().
  const std::vector<std::pair<int, double>>& closed_hand() const { return closed_hand_; }
  /// Configuration indices of passive joints (SRDF `<passive_joint>`; mimic joints take no
  /// entry), ascending: planners keep them at the value of the state they start from.
  const std::vector<int>& passive_q() const { return passive_q_; }
  /// True when configuration entry i belongs to a passive joint.
  bool IsPassiveQ(int i) const { return std::binary_search(passive_q_.begin(), passive_q_.end(), i); }

  /// Stable 64-bit hash of the kinematics and geometry (FNV-1a over names, joint data and
  /// shape sizes / mesh vertices); keys caches such as the self-collision matrix.
  std::uint64_t hash() const { return hash_; }

 private:
  /// (configuration index, value) of a posture; `what` names it in messages.
  std::vector<std::pair<int, double>> ResolvePosture(const JointPosture& posture, const std::string& what) const;

  std::string name_;
  std::vector<Link> links_;
  std::vector<Joint> joints_;
  RobotDescription description_;
  std::vector<std::string> q_names_;
  Eigen::VectorXd q_lower_;
  Eigen::VectorXd q_upper_;
  std::unordered_map<std::string, int> link_index_;
  std::unordered_map<std::string, int> joint_index_;
  std::unordered_map<std::string, int> q_index_;
  std::vector<std::pair<int, double>> open_hand_;
  std::vector<std::pair<int, double>> closed_hand_;
  std::vector<int> passive_q_;
  std::uint64_t hash_ = 0;
};

/// Sets q[i] = v for every (i, v) of `posture` (RobotModel::open_hand(), closed_hand()).
/// Throws imap::InvalidArgument when an index is outside q.
void ApplyPosture(const std::vector<std::pair<int, double>>& posture, Eigen::VectorXd& q);

/// True when q[i] == v for every (i, v) of `posture` (within `tol`).
bool HasPosture(const std::vector<std::pair<int, double>>& posture, const Eigen::VectorXd& q, double tol = 1e-9);

/// Configuration from named entries (the wire format): starts from `defaults` (size num_q(); the
/// neutral configuration when null) and sets every named entry. Throws imap::InvalidArgument
/// naming an unknown entry or a value outside its limits.
Eigen::VectorXd ConfigurationFromNamed(const RobotModel& model, const std::vector<std::pair<std::string, double>>& named,
                                       const Eigen::VectorXd* defaults = nullptr);

/// (name, value) for every configuration entry, in order.
std::vector<std::pair<std::string, double>> NamedConfiguration(const RobotModel& model, const Eigen::VectorXd& q);

}  // namespace imap::robot
