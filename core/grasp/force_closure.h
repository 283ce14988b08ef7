#pragma once
/// @file
/// Force-closure test for any number of hard-finger contacts (thesis 1.4.2-1.4.3): the grasp
/// is force closure iff the origin of wrench space is strictly inside the convex hull of the
/// primitive contact wrenches [Mishra 87]. Same exact hull search as the epsilon quality,
/// stopping as soon as an inner polytope strictly contains the origin.

#include <span>

#include "core/grasp/quality.h"

namespace imap::grasp {

/// True iff `contacts` form a force-closure grasp under `params` (friction cone model). The
/// answer does not depend on center_of_mass or torque_radius. Not allocating once `data` has
/// grown. Throws imap::InvalidArgument on bad params or non-unit normals/tangents.
bool IsForceClosure(std::span<const Contact> contacts, const WrenchSpaceParams& params, QualityData& data);

}  // namespace imap::grasp
