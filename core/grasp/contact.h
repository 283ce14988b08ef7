#pragma once
/// @file
/// A point contact with Coulomb friction (hard-finger model), thesis 1.3 / 3.4.1.

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>

namespace imap::grasp {

/// One fingertip contact on the object, everything in the object frame O.
struct Contact {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();   ///< p_OC_O, contact point [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ(); ///< inward unit normal (into the object)
  Eigen::Vector3d tangent = Eigen::Vector3d::UnitX();///< t1: unit, orthogonal to `normal`
  int face = -1;                                     ///< mesh triangle index, -1 if unknown
};

/// The default first tangent for a unit normal n: t1 = n x e_x normalised (n x e_y when
/// |n_x| >= 0.9). Same convention as /work/shared/tools/fcquality.py.
inline Eigen::Vector3d DefaultTangent(const Eigen::Vector3d& n) {
  const Eigen::Vector3d a = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return n.cross(a).normalized();
}

/// A contact at `point` with unit inward normal `normal` (normalised here) and the default
/// tangent.
inline Contact MakeContact(const Eigen::Vector3d& point, const Eigen::Vector3d& normal, int face = -1) {
  Contact c;
  c.point = point;
  c.normal = normal.normalized();
  c.tangent = DefaultTangent(c.normal);
  c.face = face;
  return c;
}

}  // namespace imap::grasp
