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

/// Per-thread scratch for quality and force-closure queries (wrench buffer + hull scratch).
struct QualityData {
  std::vector<Wrench> wrenches;  ///< grows to the largest grasp seen, then reused
  WrenchHullData hull;
};

/// Epsilon quality (exact, see wrench_hull.h) of the grasp `contacts` (any number, 0..), and
/// whether it is force closure. Not allocating once `data` has grown.
/// Throws imap::InvalidArgument on bad params or non-unit normals/tangents.
HullMargin CalcEpsilonQuality(std::span<const Contact> contacts, const WrenchSpaceParams& params,
                              QualityData& data);

}  // namespace imap::grasp
