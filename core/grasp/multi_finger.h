#pragma once
/// @file
/// Contact generation for hands whose fingers close in a plane with coupled
/// joints: the Barrett hand (thesis 3.3, algorithm 10: theta_2 = tau theta_1)
/// and the simplified human hand (thesis 3.7.1: theta_3 = tau theta_2,
/// theta_4 = 2/3 theta_3, eq. 3.19).
///
/// Hand frame H: origin at the palm centre, Z_H out of the palm towards the
/// object (the approach direction, = Z_G), fingers rooted in the palm plane.
/// Each finger is a planar chain in the plane spanned by Z_H and its closing
/// direction d (a unit vector in the palm plane); link k makes the absolute
/// angle phi_k = offset_k + gain_k * theta with Z_H, tilting towards d as the
/// actuated angle theta grows from open to closed.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "core/geometry/raycast.h"
#include "core/grasp/contact.h"
#include "core/grasp/gripper3.h"

namespace imap::grasp {

/// One finger: a planar chain of up to kMaxLinks links driven by one angle.
struct CoupledFinger {
  static constexpr int kMaxLinks = 3;
  std::string name;
  Eigen::Vector3d p_HB = Eigen::Vector3d::Zero();  ///< first joint in H, on the palm plane [m]
  double closing_angle = 0.0;  ///< direction d in the palm plane: (cos a, sin a, 0) at zero spread [rad]
  int spread_sign = 0;         ///< +1 / -1: base and d rotate by +-spread about the pivot (axis // Z_H); 0: fixed
  Eigen::Vector3d p_HS = Eigen::Vector3d::Zero();  ///< spread pivot in H (the BH8's spread joint axis) [m]
  int num_links = 2;
  std::array<double, kMaxLinks> length{};  ///< [m]
  std::array<double, kMaxLinks> gain{};    ///< d phi_k / d theta [-]
  std::array<double, kMaxLinks> offset{};  ///< phi_k at theta = 0 [rad]
  double theta_open = 0.0;     ///< actuated angle when open [rad]
  double theta_closed = 2.4;   ///< actuated angle when fully closed [rad]
  double tip_radius = 0.008;   ///< the fingertip is a sphere of this radius at the chain's end [m]
};

/// A collision shape of a robot's hand, kept by a hand model fitted to the robot
/// (FitMultiFingerHand): the hand body is then the robot's own shapes, placed by the model's
/// kinematics, instead of capsules round the chain.
struct HandShape {
  enum class Kind : std::uint8_t { kSphere, kCapsule, kBox };
  Kind kind = Kind::kBox;
  /// The finger (index into MultiFingerHandModel::fingers) whose chain link `link` carries the
  /// shape, or -1 for the palm: rigid in H, or turned about Z_H by `spread_sign` * spread round
  /// `p_HS` (the BH8's finger knuckles).
  int finger = -1;
  int link = 0;
  int spread_sign = 0;
  Eigen::Vector3d p_HS = Eigen::Vector3d::Zero();
  /// Pose in H with the finger at theta_open and the spread at 0 (capsules: axis along Z).
  Eigen::Isometry3d X_HS_open = Eigen::Isometry3d::Identity();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();  ///< box full extents [m]
  double radius = 0.0;                              ///< sphere, capsule [m]
  double length = 0.0;                              ///< capsule segment [m]
};

/// Immutable hand description for the generator.
struct MultiFingerHandModel {
  std::string type;                   ///< "barrett" or "human_hand"
  std::vector<CoupledFinger> fingers; ///< 3 for both hands of the thesis
  double spread_min = 0.0;            ///< [rad]
  double spread_max = 0.0;            ///< [rad]
  double palm_clearance = 0.005;      ///< gap kept between palm and object along Z_H [m]
  double default_standoff = 0.05;     ///< palm-to-grasp-origin distance when the approach ray misses [m]
  int closing_steps = 48;             ///< samples of theta when sweeping a fingertip
  /// The robot's hand shapes, fingertip spheres excluded (fitted models only; empty: the hand
  /// body is capsules round each finger's chain and a palm box).
  std::vector<HandShape> shapes;
};

/// Why a candidate gave no contacts.
enum class MultiFingerReject : std::uint8_t {
  kNone = 0,
  kPalmInCollision,    ///< a fingertip already touches the object when open
  kFingerMissed,       ///< a finger closed completely without touching the object
  kBackFacing,         ///< hit a back face (open or inverted mesh)
  kCount
};

/// Name of a rejection reason ("finger_missed", ...).
const char* ToString(MultiFingerReject reason);

/// The contacts of one grasp and the hand's pose and joint values.
struct MultiFingerContacts {
  static constexpr int kMaxFingers = 5;
  int num_fingers = 0;
  std::array<Contact, kMaxFingers> contacts;      ///< one per finger, inward normals
  std::array<Eigen::Vector3d, kMaxFingers> tips;  ///< fingertip centres in O [m]
  std::array<double, kMaxFingers> theta{};        ///< actuated angle at contact [rad]
  double spread = 0.0;                            ///< [rad]
  Eigen::Isometry3d X_OH;                         ///< hand (palm) frame in O
  /// Scratch ray hits of the open-hand containment test, reused across calls so
  /// that the generator does not allocate once it has grown (not an output).
  std::vector<geometry::RayHit> hits;
  /// Scratch face list of the contact bisection, reused likewise (not an output).
  std::vector<int> faces;
};

/// Answers of the fingers that do not spread (spread_sign 0) for the last palm pose, kept by
/// CalcMultiFingerContacts across the spreads of one palm pose. Valid for one hand and one
/// object only: a caller owns one per plan (and thread) and never shares it between hands or
/// objects.
struct MultiFingerMemo {
  struct Finger {
    bool valid = false;
    Eigen::Isometry3d X_OH = Eigen::Isometry3d::Identity();  ///< palm pose the answer is for
    MultiFingerReject reject = MultiFingerReject::kNone;
    Contact contact;
    Eigen::Vector3d tip = Eigen::Vector3d::Zero();
    double theta = 0.0;
  };
  std::array<Finger, MultiFingerContacts::kMaxFingers> fingers;
};

/// Inner-joint position and closing direction of `finger` at `spread`, in H.
void CalcFingerBase(const CoupledFinger& finger, double spread, Eigen::Vector3d& p_HB, Eigen::Vector3d& d_H);

/// Fingertip centre of `finger` in the hand frame for actuated angle `theta` and `spread`.
Eigen::Vector3d CalcFingertip(const CoupledFinger& finger, double theta, double spread);

/// Pose in H of hand shape `shape` with its finger at `theta` and the hand's spread at `spread`.
Eigen::Isometry3d CalcHandShapePose(const MultiFingerHandModel& hand, const HandShape& shape, double theta,
                                    double spread);

/// Thesis algorithm 10 generalised to any coupled planar finger: places the
/// palm on the approach axis of `X_OG` (at the object surface minus the
/// clearance), then closes each finger from open until its fingertip sphere
/// first touches the object. Per finger the fingertip's path is swept with
/// rays to find the facet it meets, the facet-plane equation (eq. 3.11 /
/// 3.19 with the tip radius) is solved for theta by safeguarded Newton, and
/// the result is verified against the exact sphere-to-mesh distance (falling
/// back to bisection on that distance for edge and vertex contacts).
/// Closing steps whose whole neighbourhood is free of faces are skipped by one
/// sphere-overlap test per block of steps, and the bisection tests only the faces
/// near its interval; both give exactly the result of testing every step and the
/// whole mesh (tests/core/grasp/multi_finger_test.cpp checks it bit for bit).
/// `out`'s scratch vectors grow on the first calls, then nothing allocates.
/// `standoff` [m] >= 0 moves the palm further back along -Z_G (small objects are
/// grasped with the fingertips only when the palm stays back, as the thesis'
/// hand frame half a finger length in front of the palm does).
/// With a `memo` (same hand and object on every call), the fingers that do not spread are
/// solved first and reused across calls with the same palm pose (the planner's spreads of one
/// frame): the same contacts; when several fingers fail, the reason may be another finger's.
MultiFingerReject CalcMultiFingerContacts(const MultiFingerHandModel& hand, const ObjectGeometry& object,
                                          const Eigen::Isometry3d& X_OG, double spread,
                                          MultiFingerContacts& out, double standoff = 0.0,
                                          MultiFingerMemo* memo = nullptr);

/// A Barrett BH8 hand from its link lengths [m], coupling tau, ranges [rad] and the
/// palm layout (finger 3 fixed opposite fingers 1 and 2, which spread synchronously).
/// Fingers 1 and 2 pivot about spread axes at (+-pivot_offset, 0) and carry their
/// inner joints `base_radius` from the pivot; finger 3's inner joint is at (0, -base_radius).
/// Defaults from the BH8-280 URDF (spread joints at +-0.025 m, proximal links 0.05 m).
MultiFingerHandModel MakeBarrettHand(double inner_length, double outer_length, double tau,
                                     double theta_max, double spread_max, double tip_radius,
                                     double pivot_offset = 0.025, double base_radius = 0.05);

/// The simplified human hand of thesis 3.7.1: thumb opposite index and middle; finger
/// links (proximal, middle, distal) [m], tau in theta_3 = tau theta_2, theta_4 = 2/3 theta_3.
MultiFingerHandModel MakeHumanHand(const std::array<double, 3>& index_links,
                                   const std::array<double, 3>& middle_links,
                                   const std::array<double, 3>& thumb_links, double tau,
                                   double tip_radius = 0.008);

}  // namespace imap::grasp
