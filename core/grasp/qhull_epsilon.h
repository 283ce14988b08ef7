#pragma once
/// @file
/// Reference Ferrari-Canny epsilon through a full Qhull convex hull (option "Qt", no output).
/// Slow (~3.7 ms CPU for the 24 wrenches of a 3-contact m = 8 grasp, ~9 ms for 4 contacts: the
/// octagons of coplanar cone edges make Qhull merge many facets); the oracle for
/// CalcWrenchHullMargin and its fallback.

#include <span>

#include "core/grasp/wrench_hull.h"

namespace imap::grasp {

/// Distance from the origin to the nearest facet of Qhull's hull of `w` when the origin is
/// strictly inside (by more than kHullTolerance), else force_closure = false, epsilon = 0.
/// Inputs spanning fewer than 6 dimensions (Qhull's "flat simplex" error) are not force closure.
HullMargin CalcWrenchHullMarginQhull(std::span<const Wrench> w, const char* options = "Qt");

}  // namespace imap::grasp
