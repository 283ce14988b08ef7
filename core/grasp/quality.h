#pragma once
/// @file
/// Ferrari-Canny L1 epsilon quality of a hard-finger grasp (thesis 1.4.3 eq. 1.10, 3.5.1
/// eq. 3.14-3.16; Ferrari & Canny 1992): the radius of the largest origin-centred ball inside
/// the convex hull of the primitive contact wrenches, torques scaled by lambda = 1/r.

#include <span>
#include <vector>

#include "core/grasp/contact.h"
#include "core/grasp/wrench_hull.h"
#include "core/grasp/wrench_space.h"

namespace imap::grasp {

/// Which bound on the contact forces the epsilon measures (Ferrari & Canny 1992).
enum class QualityMetric {
  kL1,    ///< sum of the normal forces <= 1: hull of the primitive wrenches (the default)
  kLInf,  ///< each normal force <= 1: hull of the Minkowski sum of conv({0} u W_i) per contact
};

/// "l1" / "linf".
const char* ToString(QualityMetric metric);

/// Per-thread scratch for quality and force-closure queries (wrench buffer + hull scratch).
struct QualityData {
  std::vector<Wrench> wrenches;  ///< grows to the largest grasp seen, then reused
  std::vector<Wrench> sums;      ///< L-infinity: the Minkowski-sum points
  WrenchHullData hull;
};

/// Largest number of Minkowski-sum points (m + 1)^n the L-infinity quality accepts.
inline constexpr int kMaxLInfPoints = 1 << 16;

/// Epsilon quality (exact, see wrench_hull.h) of the grasp `contacts` (any number, 0..), and
/// whether it is force closure. Not allocating once `data` has grown.
/// Throws imap::InvalidArgument on bad params or non-unit normals/tangents.
HullMargin CalcEpsilonQuality(std::span<const Contact> contacts, const WrenchSpaceParams& params,
                              QualityData& data);

/// The L-infinity variant: each contact force has normal component in [0, 1], so the wrench
/// set is the Minkowski sum over contacts of conv({0} u {w_i1..w_im}), whose hull is that of
/// the (m + 1)^n sums choosing one of {0, w_i1, .., w_im} per contact; epsilon is the distance
/// from the origin to its nearest facet (same exact hull search as the L1 quality). Always
/// >= the L1 epsilon, equal for one contact; force closure iff the L1 grasp is.
/// Throws imap::InvalidArgument when (m + 1)^n > kMaxLInfPoints.
HullMargin CalcEpsilonQualityLInf(std::span<const Contact> contacts, const WrenchSpaceParams& params,
                                  QualityData& data);

/// Dispatches on `metric`.
HullMargin CalcEpsilonQuality(std::span<const Contact> contacts, const WrenchSpaceParams& params,
                              QualityMetric metric, QualityData& data);

/// The points whose hull is the L-infinity wrench set (for oracles): (m + 1)^n sums, written
/// to `out` (resized); the primitive wrenches of `contacts` are computed here.
void CalcLInfWrenchPoints(std::span<const Contact> contacts, const WrenchSpaceParams& params,
                          std::vector<Wrench>& primitive, std::vector<Wrench>& out);

}  // namespace imap::grasp
