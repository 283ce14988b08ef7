#pragma once
/// @file
/// Stable-grasp penalty of a contact on its mesh facet (thesis 3.5.2, fig. 3.12): contacts
/// near the facet's border are penalised. The facet's incircle (incentre I, radius
/// R = area / semi-perimeter, area by Heron's formula, eq. 3.17) splits it into regions:
/// 1: within R_c/2 of I; 2: within R_c of I; 3: beyond. (The thesis prints eq. 3.17 as
/// sqrt(s(s-a)(s-b)(s-c)/s), which is sqrt(A^2/s); the inradius is A/s = 2A/perimeter, used here.)

#include <Eigen/Core>

namespace imap::grasp {

/// A triangular facet's incircle.
struct Incircle {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();  ///< incentre I [m]
  double radius = 0.0;                               ///< R = A / s [m]
};

/// Penalty weights of the three regions (dimensionless; larger is worse).
struct StabilityWeights {
  double inner = 0.0;   ///< region 1, |p - I| <= R_c / 2
  double middle = 0.5;  ///< region 2, R_c / 2 < |p - I| <= R_c
  double outer = 1.0;   ///< region 3, |p - I| > R_c
};

/// Incircle of triangle (a, b, c): I = (|BC| a + |CA| b + |AB| c) / perimeter, radius from
/// Heron's formula. Throws imap::InvalidArgument for a degenerate (zero-area) triangle.
Incircle CalcIncircle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);

/// Region (1, 2 or 3) of `point` on triangle (a, b, c) for region radius `region_radius`
/// (R_c > 0 [m], usually the incircle radius); the distance is measured from the incentre.
int CalcStabilityRegion(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                        const Eigen::Vector3d& point, double region_radius);

/// Penalty weight of `point` (thesis 3.5.2): weights.inner / middle / outer for regions
/// 1 / 2 / 3. Throws imap::InvalidArgument on a degenerate triangle or R_c <= 0.
double CalcStabilityPenalty(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                            const Eigen::Vector3d& point, double region_radius,
                            const StabilityWeights& weights = {});

}  // namespace imap::grasp
