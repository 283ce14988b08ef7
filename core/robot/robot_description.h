#pragma once
/// @file
/// What a URDF does not say about a mobile manipulator, read from a small JSON sidecar
/// (robot_loader.h parses it; deploy/models/robots/README.md documents the format) and, when
/// the sidecar names one, MoveIt's SRDF (srdf.h): the arm chain, the end-effector and its type
/// and parameters, its open and closed postures, the tool frame, the mobile base's degrees of
/// freedom with their bounds, link pairs never checked and passive joints.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace imap::robot {

/// Degrees of freedom of the mobile base (thesis 5.1.2: holonomic Nomadic 4000 or
/// differential-drive Neobotix). Both are configured by (x, y, yaw); a differential
/// base only restricts the motions between configurations (planning), not the poses.
enum class BaseType { kFixed, kHolonomic, kDifferential };

/// Mobile base: the root link's pose in the world is Planar(x, y, yaw).
struct BaseDescription {
  BaseType type = BaseType::kFixed;
  Eigen::Vector2d x_bounds{-10.0, 10.0};     ///< [m]
  Eigen::Vector2d y_bounds{-10.0, 10.0};     ///< [m]
  Eigen::Vector2d yaw_bounds{-M_PI, M_PI};   ///< [rad]
};

/// How arm IK is solved.
enum class IkKind { kAnalyticSphericalWrist, kNumeric };

/// The manipulator arm: the serial chain from `base_link` to `tip_link`.
struct ArmDescription {
  std::string base_link;
  std::string tip_link;
  IkKind ik = IkKind::kNumeric;
};

/// Two-finger gripper with three spherical fingertips (thesis 3.3.1, fig. 5.1a/c):
/// one finger carries two tips R apart, the opposite finger one tip.
struct Gripper3Params {
  double tip_radius = 0.0;    ///< R_f [m]
  double tip_spacing = 0.0;   ///< R, distance between the two tips of one finger [m]
  double min_opening = 0.0;   ///< distance between the finger planes, closed [m]
  double max_opening = 0.0;   ///< open [m]
  std::string opening_joint;  ///< joint driving the opening (may be empty)
};

/// Barrett BH8-series hand (thesis 3.3.2): three fingers with an actuated inner link and
/// an outer link coupled by theta_outer = tau * theta_inner; two fingers spread synchronously.
struct BarrettParams {
  double inner_link_length = 0.0;   ///< [m] inner (medial) joint to outer (distal) joint
  double outer_link_length = 0.0;   ///< [m] distal joint to fingertip
  double coupling = 0.0;            ///< tau [-]
  double inner_min = 0.0, inner_max = 0.0;    ///< inner joint range [rad]
  double spread_min = 0.0, spread_max = 0.0;  ///< spread range [rad]
  double finger_radius = 0.0;       ///< finger half-thickness used for contacts [m]
};

/// One finger of the simplified human hand (thesis 3.7.1).
struct HumanFinger {
  std::string name;
  std::vector<double> link_lengths;  ///< proximal, middle, distal [m]
  double coupling = 0.0;             ///< tau in theta3 = tau * theta2 [-]
  double distal_coupling = 2.0 / 3.0;  ///< theta4 = (2/3) theta3 [Rijkema 91]
};

/// Simplified human hand of thesis 3.7.1.
struct HumanHandParams {
  std::vector<HumanFinger> fingers;
};

/// End-effector type and parameters.
using EndEffectorParams = std::variant<Gripper3Params, BarrettParams, HumanHandParams>;

/// Name of the end-effector type as in the sidecar ("gripper3", "barrett", "human_hand").
const char* EndEffectorTypeName(const EndEffectorParams& params);

/// A named hand posture: (joint name, value [rad or m]) for the hand's joints. A mimic joint's
/// value must agree with its source's; joints not listed keep their current value.
using JointPosture = std::vector<std::pair<std::string, double>>;

/// The end-effector: which links it consists of, its parameters and its named postures.
struct EndEffectorDescription {
  std::vector<std::string> links;
  EndEffectorParams params;
  /// The open hand, before approaching and after releasing (empty: not given; tasks then keep
  /// the hand as the start state has it).
  JointPosture open = {};
  /// The closed hand, nothing in it (empty: not given).
  JointPosture closed = {};
};

struct Srdf;

/// What the sidecar takes from its SRDF ("srdf": the file; names of the SRDF elements used).
/// robot_loader.cpp resolves it into the other fields of RobotDescription before the model
/// is built.
struct SrdfSelection {
  std::shared_ptr<const Srdf> srdf;  ///< null: the sidecar names no SRDF
  std::string arm_group;             ///< "arm": {"group"}; empty: arm given by links
  std::string end_effector;          ///< "end_effector": {"srdf_end_effector"}; empty: the default
  std::string open_state;            ///< "end_effector": {"open": "<group_state>"}
  std::string closed_state;          ///< "end_effector": {"closed": "<group_state>"}
  bool base_given = false;           ///< the sidecar has "base" (it wins over a virtual joint)
  bool end_effector_given = false;        ///< the sidecar has "end_effector"
  bool end_effector_links_given = false;  ///< the sidecar lists end_effector.links
};

/// Tool frame T: a fixed pose on a link (grasp frames are expressed in T).
struct ToolFrame {
  std::string link;
  Eigen::Isometry3d X_LT = Eigen::Isometry3d::Identity();
};

/// Everything the sidecar adds to the URDF.
struct RobotDescription {
  std::string name;  ///< empty: use the URDF's
  BaseDescription base;
  ArmDescription arm;            ///< empty names: the robot has no arm
  EndEffectorDescription end_effector;
  ToolFrame tool;                ///< empty link: the arm tip with identity
  /// Pairs of links never checked against each other, beyond the computed matrix (sidecar).
  std::vector<std::pair<std::string, std::string>> disabled_collisions;
  /// The SRDF's `<disable_collisions>` pairs, merged with the computed matrix as
  /// disabled_collisions are (kept apart to report where the two disagree).
  std::vector<std::pair<std::string, std::string>> srdf_disabled_collisions = {};
  /// Joints that are not actuated (SRDF `<passive_joint>`): never planned, they keep the value
  /// of the state they start from (see RobotModel::passive_q).
  std::vector<std::string> passive_joints = {};
  /// The sidecar's SRDF and what it uses of it.
  SrdfSelection srdf = {};
};

}  // namespace imap::robot
