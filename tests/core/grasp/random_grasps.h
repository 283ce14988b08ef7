#pragma once
/// @file
/// Random hard-finger grasps for the grasp tests: contacts on a sphere, a cylinder or a box,
/// inward normals perturbed by up to `max_tilt` rad, so that many grasps lie near the
/// force-closure boundary.

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/common/rng.h"
#include "core/grasp/contact.h"
#include "core/grasp/wrench_space.h"

namespace imap::grasp::testing {

struct RandomGrasp {
  std::vector<Contact> contacts;
  WrenchSpaceParams params;
};

inline Eigen::Vector3d RandomUnit(Rng& rng) {
  Eigen::Vector3d v(rng.Normal(), rng.Normal(), rng.Normal());
  return v.normalized();
}

/// Tilts unit n by an angle uniform in [0, max_tilt] about a random axis orthogonal to it.
inline Eigen::Vector3d Tilt(const Eigen::Vector3d& n, double max_tilt, Rng& rng) {
  Eigen::Vector3d axis = n.cross(RandomUnit(rng));
  if (axis.norm() < 1e-9) return n;
  return (Eigen::AngleAxisd(rng.Uniform(0.0, max_tilt), axis.normalized()) * n).normalized();
}

/// A random grasp of `num_contacts` contacts on one of three shapes (chosen at random).
inline RandomGrasp MakeRandomGrasp(Rng& rng, int num_contacts, double max_tilt = 0.6) {
  RandomGrasp g;
  g.params.friction = rng.Uniform(0.1, 1.0);
  g.params.num_edges = 8;
  const int shape = static_cast<int>(rng.UniformIndex(3));
  const Eigen::Vector3d half(rng.Uniform(0.3, 1.0), rng.Uniform(0.3, 1.0), rng.Uniform(0.3, 1.0));
  for (int i = 0; i < num_contacts; ++i) {
    Eigen::Vector3d p, n;
    if (shape == 0) {  // sphere of radius half.x()
      const Eigen::Vector3d u = RandomUnit(rng);
      p = half.x() * u;
      n = -u;
      g.params.torque_radius = half.x();
    } else if (shape == 1) {  // cylinder radius half.x(), half height half.z(), side only
      const double a = rng.Uniform(0.0, 2.0 * std::numbers::pi);
      p = Eigen::Vector3d(half.x() * std::cos(a), half.x() * std::sin(a), rng.Uniform(-half.z(), half.z()));
      n = Eigen::Vector3d(-std::cos(a), -std::sin(a), 0.0);
      g.params.torque_radius = std::hypot(half.x(), half.z());
    } else {  // box with half extents `half`
      const int ax = static_cast<int>(rng.UniformIndex(3));
      const double s = rng.Uniform() < 0.5 ? -1.0 : 1.0;
      for (int k = 0; k < 3; ++k) p[k] = rng.Uniform(-half[k], half[k]);
      p[ax] = s * half[ax];
      n = Eigen::Vector3d::Zero();
      n[ax] = -s;
      g.params.torque_radius = half.norm();
    }
    g.contacts.push_back(MakeContact(p, Tilt(n, max_tilt, rng)));
    // Random first tangent, so the cone edges are not aligned with the shapes' axes.
    const Contact& c = g.contacts.back();
    g.contacts.back().tangent = Eigen::AngleAxisd(rng.Uniform(0.0, 2.0 * std::numbers::pi), c.normal) * c.tangent;
  }
  return g;
}

}  // namespace imap::grasp::testing
