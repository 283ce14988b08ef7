#pragma once
/// @file
/// Li's geometric force-closure test for three hard-finger contacts (thesis 3.4.1, eq. 3.12-
/// 3.13; J.-W. Li, M.-H. Jin, H. Liu, "A new algorithm for three-finger force-closure grasp
/// of polygonal objects", ICRA 2003, and its 3-D extension by Li, Liu & Cai 2003).
///
/// A 3-D three-finger grasp is force closure iff (1) the contacts span a plane S_p (the contact
/// plane) and every friction cone cuts S_p in a wedge with non-empty interior, bounded by the
/// unit vectors n_i1, n_i2; and (2) these planar wedges form a 2-D force-closure grasp.
/// Condition (1) follows because in any equilibrium the force at C_k has zero moment about
/// the line C_iC_j, so it lies in S_p (eq. 3.12).
///
/// 2-D step. Equilibrium with three non-parallel forces needs concurrent lines of action: a
/// point P with C_iP strictly inside the double wedge of cone i, (C_iP x n_i1).(C_iP x n_i2) < 0
/// (eq. 3.13), and forces f_i = +-C_iP (the sign picks the half of the double wedge that is the
/// cone) that positively span the plane. Li's "disposition H" removes the parts of each cone
/// that cannot give opposite moments about the other contacts (eq. 3.12); the boundaries it
/// introduces are the lines C_iC_j, across which f_i x f_j changes sign. So the feasible set of
/// P is a union of open cells of the arrangement of the 9 lines {cone boundary lines through
/// C_i along n_i1, n_i2} and {C_iC_j}, and Li's candidate points are the pairwise
/// intersections B of these lines. What we do differently, and why: Li tests B itself against
/// the third cone; B lies on two boundaries, where the strict inequality fails in degenerate
/// configurations (B at an apex, three lines through B, the all-parallel case). We test one
/// interior point of every cell around each B instead, which is exact, still only O(9^2)
/// operations, and needs no case analysis.
///
/// Cones: the same m-edge polyhedral cones as the wrench-space test (num_edges >= 3), so the
/// two tests agree exactly; num_edges = 0 uses the circular Coulomb cone.

#include <array>
#include <span>

#include "core/grasp/contact.h"

namespace imap::grasp {

/// Why Li's test accepted or rejected a grasp.
enum class LiOutcome {
  kForceClosure,
  kCollinearContacts,   ///< the three points span no plane
  kConeMissesPlane,     ///< some friction cone meets S_p only in its apex or a boundary ray
  kNoEquilibriumPoint,  ///< the planar wedges admit no strictly internal equilibrium
};

/// Li's force-closure test for exactly three contacts with friction `friction` (mu >= 0) and
/// friction cones of `num_edges` edges (0 = circular cone, else 3..64; the edge directions
/// follow each contact's tangent as in wrench_space.h). Throws imap::InvalidArgument on a
/// contact count other than 3, a bad mu or edge count.
LiOutcome TestForceClosureLi(std::span<const Contact> contacts, double friction, int num_edges = 8);

/// TestForceClosureLi(...) == LiOutcome::kForceClosure.
inline bool IsForceClosureLi(std::span<const Contact> contacts, double friction, int num_edges = 8) {
  return TestForceClosureLi(contacts, friction, num_edges) == LiOutcome::kForceClosure;
}

}  // namespace imap::grasp
