#pragma once
/// @file
/// Contact generation for the two-finger, three-fingertip gripper (thesis 3.2.3,
/// algorithm 9): one finger carries two spherical tips a distance R apart, the
/// opposite finger one tip; all tips have radius R_f.

#include <Eigen/Geometry>
#include <array>
#include <cstdint>

#include "core/geometry/raycast.h"
#include "core/grasp/contact.h"

namespace imap::grasp {

/// Immutable gripper description (the sidecar's gripper3 block).
struct Gripper3Model {
  double tip_radius = 0.01;    ///< R_f, radius of each spherical fingertip [m]
  double tip_spacing = 0.04;   ///< R, distance between the two tip centres of the double finger [m]
  double min_opening = 0.0;    ///< smallest distance between the fingers' tip-centre lines [m]
  double max_opening = 0.12;   ///< largest distance between the fingers' tip-centre lines [m]
};

/// Why a candidate frame gave no contacts (counted in the planner statistics).
enum class Gripper3Reject : std::uint8_t {
  kNone = 0,
  kNoFirstContact,     ///< the ray along X from outside missed the object
  kNoSecondContact,    ///< no facet plane offset by R_f meets the circle of radius R
  kNoThirdContact,     ///< the ray from the midpoint missed, or hit off its facet
  kBackFacing,         ///< a ray from outside hit a back face (open or inverted mesh)
  kOpeningOutOfRange,  ///< the fingers would have to open wider (or closer) than the hand can
  kCount
};

/// Human-readable name of a rejection reason ("no_first_contact", ...).
const char* ToString(Gripper3Reject reason);

/// Result of algorithm 9 for one frame: three contacts, the relocated frame and
/// the tip centres (P'_i) in the object frame.
struct Gripper3Contacts {
  std::array<Contact, 3> contacts;       ///< P1, P2 (double finger), P3 (single finger)
  std::array<Eigen::Vector3d, 3> tips;   ///< fingertip sphere centres P'_1, P'_2, P'_3 [m]
  Eigen::Isometry3d X_OG;                ///< relocated grasp frame, origin at the new centre
  double opening = 0.0;                  ///< distance from P'_3 to the midpoint of P'_1 P'_2 along X [m]
};

/// The object as the generators see it: a ray caster on its mesh (frame O) and
/// a length larger than the object (rays start that far out).
struct ObjectGeometry {
  const geometry::RayCaster& caster;
  double extent;  ///< > bounding-box diagonal [m]
};

/// How far [m] a fingertip found by CalcGripper3Contacts may reach into the object,
/// at most: the tip traces stop within this of touching (1e-12 of `extent`), and each
/// ends with an exact closest-point query of the tip centre over the whole mesh.
inline double Gripper3TraceTolerance(double extent) { return 1e-12 * extent; }

/// The robot tool frame T of a gripper3 grasp in its grasp frame G: the same origin, Z_T = Z_G
/// (approach), Y_T = X_G (the fingers close along it), X_T = -Y_G.
inline Eigen::Matrix3d Gripper3ToolAxesInGrasp() {
  Eigen::Matrix3d R;
  R << -Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ();
  return R;
}

/// Thesis algorithm 9. `X_OG` is the candidate grasp frame in the object frame O
/// (see grasp_frames.h for the axes). Contacts carry the inward unit normal and
/// a tangent t1 = normalise(Z_G x n). Returns kNone and fills `out`, or the
/// reason there is no grasp. No allocation.
Gripper3Reject CalcGripper3Contacts(const Gripper3Model& hand, const ObjectGeometry& object,
                                    const Eigen::Isometry3d& X_OG, Gripper3Contacts& out);

}  // namespace imap::grasp
