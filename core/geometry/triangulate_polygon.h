#pragma once
/// @file
/// Triangulation of a planar polygon with holes by ear clipping with hole
/// bridging (Eberly, "Triangulation by Ear Clipping", Geometric Tools 2002;
/// Meisters 1975 two-ears theorem). Used for the caps of plane_split.h.
///
/// Every input point appears in the output: boundary points collinear with
/// their neighbours are taken out before clipping and put back by splitting
/// the one triangle on their boundary edge into a fan, so a cap meets the cut
/// faces edge for edge (no T-junctions) without zero-area triangles.

#include <vector>

#include <Eigen/Core>

namespace imap::geometry {

/// Reusable buffers of TriangulatePolygon (keep one per thread to avoid allocation).
struct PolygonTriangulationScratch {
  struct Node {
    int point;  ///< index into the points
    int prev;
    int next;
    bool reflex = false;  ///< reflex or flat corner (only those can block an ear)
  };
  std::vector<Node> nodes;
  std::vector<int> loop_start;
  std::vector<int> hole_order;
  struct Chain {
    int from;   ///< point index of the edge start
    int to;     ///< point index of the edge end
    int begin;  ///< first collinear point in `chain_points`
    int count;
  };
  std::vector<Chain> chains;
  std::vector<int> chain_points;
  std::vector<Eigen::Vector3i> work;
};

/// Triangulates the polygon whose boundary loops are `loops` (indices into
/// `points`, 2-D coordinates): loops[0] the outer boundary, counter-clockwise;
/// loops[1..] holes inside it, clockwise; loops must not cross (they may touch
/// at shared points). Appends counter-clockwise triangles (point indices) to
/// `triangles`. Returns false when some part could not be triangulated
/// (degenerate or self-intersecting input); the triangles found are kept.
/// A boundary point within `collinear_tolerance` [length] of the line through
/// its neighbours (or at an angle below 1e-10 rad) is treated as collinear.
/// Cost O(n^2) for n points in the worst case.
bool TriangulatePolygon(const std::vector<Eigen::Vector2d>& points,
                        const std::vector<std::vector<int>>& loops,
                        std::vector<Eigen::Vector3i>& triangles,
                        PolygonTriangulationScratch& scratch, double collinear_tolerance = 0.0);

}  // namespace imap::geometry
