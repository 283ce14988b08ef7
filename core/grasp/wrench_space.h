#pragma once
/// @file
/// Primitive contact wrenches of a grasp: each friction cone is replaced by an m-edge
/// polyhedral cone (thesis 1.3, eq. 1.6-1.8, 3.14-3.16; Ferrari & Canny 1992).

#include <Eigen/Core>
#include <span>

#include "core/grasp/contact.h"

namespace imap::grasp {

/// A wrench (f, lambda * tau) in R^6: force [N-ish, unit normal force] then scaled torque.
using Wrench = Eigen::Matrix<double, 6, 1>;

/// Largest supported number of friction-cone edges.
inline constexpr int kMaxConeEdges = 64;

/// How contact forces become primitive wrenches.
struct WrenchSpaceParams {
  double friction = 0.5;  ///< Coulomb coefficient mu >= 0; mu = 0 gives one wrench per contact
  int num_edges = 8;      ///< m, edges of the polyhedral friction cone, 3..kMaxConeEdges
  Eigen::Vector3d center_of_mass = Eigen::Vector3d::Zero();  ///< p_OM_O, torque origin [m]
  double torque_radius = 1.0;  ///< r [m], largest distance from the COM to the surface;
                               ///< torques are scaled by lambda = 1/r (scale invariance)
};

/// Number of primitive wrenches for `num_contacts` contacts: n*m, or n when mu = 0.
int NumPrimitiveWrenches(int num_contacts, const WrenchSpaceParams& params);

/// Throws imap::InvalidArgument when a parameter is out of range (message names it).
void CheckWrenchSpaceParams(const WrenchSpaceParams& params);

/// cos and sin of the friction-cone edge angles 2 pi j / m, j < m, for one m.
struct ConeEdgeAngles {
  double cos[kMaxConeEdges];
  double sin[kMaxConeEdges];
};
/// The edge angles for m edges, 1 <= m <= kMaxConeEdges: tabulated once per process (the same
/// std::cos / std::sin values a per-call loop would compute), read-only, thread-safe.
const ConeEdgeAngles& GetConeEdgeAngles(int m);

/// Writes the primitive wrenches w_ij = (f_ij, lambda (p_i - c) x f_ij) with
/// f_ij = n_i + mu (cos(2 pi j/m) t1 + sin(2 pi j/m) t2), t2 = n_i x t1 (normal component 1:
/// the "sum of normal forces <= 1" L1 convention) into `out`, contact-major; returns the count.
/// `out` is caller-owned, size >= NumPrimitiveWrenches(); nothing is allocated.
/// Throws imap::InvalidArgument on bad params, a short buffer or a non-unit normal/tangent.
int CalcPrimitiveWrenches(std::span<const Contact> contacts, const WrenchSpaceParams& params,
                          std::span<Wrench> out);

}  // namespace imap::grasp
