#include "core/decomposition/concavity.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>

#include "core/common/check.h"
#include "core/decomposition/box_tree.h"
#include "core/geometry/raycast.h"

namespace imap::decomposition {
namespace {

using geometry::Mesh;

/// Per-thread scratch of AnalyzeConcavity: reused, so repeated analyses of parts
/// of similar size do not allocate.
struct Scratch {
  std::vector<int> twin;
  std::vector<int> vf_start, vf;  // vertex -> outgoing half-edges (CSR)
  std::vector<int> vt;            // per vf entry: the half-edge's end vertex
  std::vector<int> hull_to_mesh;  // hull vertex -> mesh vertex
  std::vector<double> facet_area, covered_area;
  std::vector<char> is_bridge;
  std::vector<int> ft_start, ft;  // facet -> hull triangles (CSR)
  std::vector<std::pair<int, int>> pocket_facet, rim;
  std::vector<int> pb_start, pb;  // pocket -> bridge facets (CSR)
  std::vector<int> stack;
  std::vector<geometry::Aabb> facet_box;  // bridge facet -> box of its polygon
  internal::BoxTree tree;                 // per-pocket trees over bridge facets
  std::vector<int> pocket_root;
  std::vector<Eigen::Vector3d> normal;    // unit face normals
};

Scratch& ThreadScratch() {
  thread_local Scratch s;
  return s;
}

/// Straight-line distance from p to the convex polygon of hull facet `facet`,
/// through its triangles (the polygon is the union of its fan).
double DistanceToFacet(const geometry::ConvexHull& hull, const Scratch& s, int facet, const Eigen::Vector3d& p,
                       double bound) {
  double best = bound;
  const Mesh& h = hull.mesh;
  const Eigen::Vector3d n = hull.planes[facet].head<3>();
  for (int k = s.ft_start[facet]; k < s.ft_start[facet + 1]; ++k) {
    const int t = s.ft[k];
    const Eigen::Vector3d& a = h.corner(t, 0);
    const Eigen::Vector3d& b = h.corner(t, 1);
    const Eigen::Vector3d& c = h.corner(t, 2);
    // Projection inside the triangle: the distance is the plane distance (the minimum).
    const bool inside = n.dot((b - a).cross(p - a)) >= 0.0 && n.dot((c - b).cross(p - b)) >= 0.0 &&
                        n.dot((a - c).cross(p - c)) >= 0.0;
    if (inside) return std::min(best, std::abs(n.dot(p - a)));
    best = std::min(best, (geometry::ClosestPointOnTriangle(p, a, b, c) - p).norm());
  }
  return best;
}

}  // namespace

bool TryBuildTwins(const Mesh& mesh, std::vector<int>& twin, std::string* error) {
  const int nv = mesh.num_vertices(), nf = mesh.num_triangles();
  Scratch& s = ThreadScratch();
  // Outgoing half-edges per vertex (CSR), then each half-edge finds b -> a among b's.
  s.vf_start.assign(nv + 1, 0);
  for (int f = 0; f < nf; ++f) {
    const auto& t = mesh.triangles[f];
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= nv) {
        if (error) *error = fmt::format("triangle {} indexes vertex {}, outside the {} vertices", f, t[k], nv);
        return false;
      }
      ++s.vf_start[t[k] + 1];
    }
  }
  std::partial_sum(s.vf_start.begin(), s.vf_start.end(), s.vf_start.begin());
  s.vf.resize(3 * static_cast<std::size_t>(nf));
  s.vt.resize(3 * static_cast<std::size_t>(nf));
  s.stack.assign(s.vf_start.begin(), s.vf_start.end() - 1);  // fill cursor
  for (int f = 0; f < nf; ++f) {
    const auto& t = mesh.triangles[f];
    for (int k = 0; k < 3; ++k) {
      const int i = s.stack[t[k]]++;
      s.vf[i] = 3 * f + k;        // half-edge from corner k ...
      s.vt[i] = t[(k + 1) % 3];   // ... to this vertex
    }
  }
  // Each pair is found from its first half-edge in face order and set both ways; a
  // half-edge whose twin is already taken means a doubled edge (not a 2-manifold).
  twin.assign(3 * static_cast<std::size_t>(nf), -1);
  for (int f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      if (twin[3 * f + k] >= 0) continue;
      const int a = mesh.triangles[f][k], b = mesh.triangles[f][(k + 1) % 3];
      int found = -1, count = 0;
      for (int i = s.vf_start[b]; i < s.vf_start[b + 1]; ++i) {
        if (s.vt[i] == a) found = s.vf[i], ++count;
      }
      int bad_a = a, bad_b = b, bad_face = f;
      if (count == 1 && twin[found] >= 0) {  // b -> a already pairs another a -> b: it has two
        bad_a = b, bad_b = a, bad_face = found / 3, count = 2;
      }
      if (count != 1) {
        if (error) {
          *error = fmt::format("mesh is not a closed oriented 2-manifold: edge ({}, {}) of triangle {} has {} "
                               "opposite half-edges (expected 1)",
                               bad_a, bad_b, bad_face, count);
        }
        return false;
      }
      twin[3 * f + k] = found;
      twin[found] = 3 * f + k;
    }
  }
  return true;
}

void BuildTwins(const Mesh& mesh, std::vector<int>& twin) {
  std::string error;
  IMAP_CHECK_ARG(TryBuildTwins(mesh, twin, &error), error);
}

bool TryAnalyzeConcavity(const Mesh& mesh, const ConcavityOptions& options, ConcavityAnalysis& out,
                         std::string* error) {
  IMAP_CHECK_ARG(!mesh.empty(), "AnalyzeConcavity: mesh has no triangles");
  IMAP_CHECK_ARG(options.hull_tolerance > 0.0 && std::isfinite(options.hull_tolerance),
                 fmt::format("hull_tolerance must be > 0, got {}", options.hull_tolerance));
  Scratch& s = ThreadScratch();
  const int nv = mesh.num_vertices(), nf = mesh.num_triangles();
  if (!TryBuildTwins(mesh, s.twin, error)) return false;  // also leaves vertex -> outgoing half-edges in s.vf
  const double diag = mesh.CalcBoundingBox().diagonal();
  // `options.stop` is polled between the stages and every kStopPollNotches notches.
  const auto stopped = [&] {
    if (!options.stop.stop_requested()) return false;
    if (error) *error = "stopped";
    return true;
  };
  if (stopped()) return false;
  out.hull = geometry::CalcConvexHull(mesh, options.hull_tolerance * diag);
  if (stopped()) return false;
  const geometry::ConvexHull& hull = out.hull;
  const int num_facets = static_cast<int>(hull.planes.size());

  // Pockets: faces on no hull facet, edge-connected components.
  out.pocket_of_face.assign(nf, -2);
  for (const auto& faces : hull.mesh_faces_on_facet) {
    for (const int f : faces) out.pocket_of_face[f] = -1;
  }
  out.num_pockets = 0;
  out.num_pocket_faces = 0;
  for (int f0 = 0; f0 < nf; ++f0) {
    if (out.pocket_of_face[f0] != -2) continue;
    const int id = out.num_pockets++;
    s.stack.assign(1, f0);
    out.pocket_of_face[f0] = id;
    while (!s.stack.empty()) {
      const int f = s.stack.back();
      s.stack.pop_back();
      ++out.num_pocket_faces;
      for (int k = 0; k < 3; ++k) {
        const int g = s.twin[3 * f + k] / 3;
        if (out.pocket_of_face[g] == -2) {
          out.pocket_of_face[g] = id;
          s.stack.push_back(g);
        }
      }
    }
  }

  // Bridges: hull facets whose area the mesh faces on them do not cover.
  s.facet_area.assign(num_facets, 0.0);
  s.covered_area.assign(num_facets, 0.0);
  s.ft_start.assign(num_facets + 1, 0);
  for (int t = 0; t < hull.mesh.num_triangles(); ++t) {
    s.facet_area[hull.facet_of_triangle[t]] += hull.mesh.FaceArea(t);
    ++s.ft_start[hull.facet_of_triangle[t] + 1];
  }
  std::partial_sum(s.ft_start.begin(), s.ft_start.end(), s.ft_start.begin());
  s.ft.resize(hull.mesh.triangles.size());
  s.stack.assign(s.ft_start.begin(), s.ft_start.end() - 1);
  for (int t = 0; t < hull.mesh.num_triangles(); ++t) s.ft[s.stack[hull.facet_of_triangle[t]]++] = t;
  out.bridges.clear();
  s.is_bridge.assign(num_facets, 0);
  for (int p = 0; p < num_facets; ++p) {
    for (const int f : hull.mesh_faces_on_facet[p]) s.covered_area[p] += mesh.FaceArea(f);
    if (s.covered_area[p] < s.facet_area[p] * (1.0 - 1e-6)) {
      s.is_bridge[p] = 1;
      out.bridges.push_back(p);
    }
  }

  // Hull vertices are the extreme input points in ascending input order: match them.
  s.hull_to_mesh.assign(hull.mesh.num_vertices(), -1);
  for (int v = 0, j = 0; v < nv && j < hull.mesh.num_vertices(); ++v) {
    if (s.vf_start[v + 1] > s.vf_start[v] && mesh.vertices[v] == hull.mesh.vertices[j]) s.hull_to_mesh[j++] = v;
  }
  // Pocket -> bridge facets touching its rim (a corner of the facet is a pocket vertex).
  s.pocket_facet.clear();
  for (int t = 0; t < hull.mesh.num_triangles(); ++t) {
    const int p = hull.facet_of_triangle[t];
    if (!s.is_bridge[p]) continue;
    for (int k = 0; k < 3; ++k) {
      const int v = s.hull_to_mesh[hull.mesh.triangles[t][k]];
      if (v < 0) continue;
      for (int i = s.vf_start[v]; i < s.vf_start[v + 1]; ++i) {
        const int q = out.pocket_of_face[s.vf[i] / 3];
        if (q >= 0) s.pocket_facet.emplace_back(q, p);
      }
    }
  }
  // ... or whose plane holds a rim vertex of the pocket (an end of an edge between a
  // pocket face and a face on the hull): a mug's cavity meets the rim's facet along
  // the inner rim, whose vertices are not hull corners.
  s.rim.clear();
  for (int f = 0; f < nf; ++f) {
    const int q = out.pocket_of_face[f];
    if (q < 0) continue;
    for (int k = 0; k < 3; ++k) {
      if (out.pocket_of_face[s.twin[3 * f + k] / 3] >= 0) continue;
      s.rim.emplace_back(mesh.triangles[f][k], q);
      s.rim.emplace_back(mesh.triangles[f][(k + 1) % 3], q);
    }
  }
  std::sort(s.rim.begin(), s.rim.end());
  s.rim.erase(std::unique(s.rim.begin(), s.rim.end()), s.rim.end());
  const double on_plane = 4.0 * hull.tolerance;
  for (const auto& [v, q] : s.rim) {
    const Eigen::Vector3d& x = mesh.vertices[v];
    for (const int p : out.bridges) {
      const auto& pl = hull.planes[p];
      if (std::abs(pl.head<3>().dot(x) - pl[3]) <= on_plane) s.pocket_facet.emplace_back(q, p);
    }
  }
  std::sort(s.pocket_facet.begin(), s.pocket_facet.end());
  s.pocket_facet.erase(std::unique(s.pocket_facet.begin(), s.pocket_facet.end()), s.pocket_facet.end());
  s.pb_start.assign(out.num_pockets + 1, 0);
  s.pb.clear();
  for (const auto& [q, p] : s.pocket_facet) {
    ++s.pb_start[q + 1];
    s.pb.push_back(p);
  }
  std::partial_sum(s.pb_start.begin(), s.pb_start.end(), s.pb_start.begin());

  if (stopped()) return false;
  // Notches: reflex edges. Edge a -> b of face f0 with neighbour f1 is reflex when
  // (n0 x n1) . (b - a) < 0 (for a convex edge the cross product runs along it).
  out.notches.clear();
  s.normal.resize(nf);
  for (int f = 0; f < nf; ++f) s.normal[f] = mesh.FaceNormal(f);
  for (int f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int h = s.twin[3 * f + k];
      const int g = h / 3;
      if (g < f || (g == f && h < 3 * f + k)) continue;  // each edge once
      const int a = mesh.triangles[f][k], b = mesh.triangles[f][(k + 1) % 3];
      const Eigen::Vector3d& n0 = s.normal[f];
      const Eigen::Vector3d& n1 = s.normal[g];
      const Eigen::Vector3d e = mesh.vertices[b] - mesh.vertices[a];
      const Eigen::Vector3d x = n0.cross(n1);
      const double elen = e.norm();
      if (elen <= 0.0 || n0.isZero() || n1.isZero()) continue;
      const double along = x.dot(e) / elen;  // = -sin(bend) for a reflex edge
      if (along >= 0.0) continue;
      const double bend = std::atan2(x.norm(), n0.dot(n1));
      if (bend <= options.notch_min_angle) continue;
      Notch notch;
      notch.v0 = a, notch.v1 = b, notch.face0 = f, notch.face1 = g, notch.bend = bend;
      notch.pocket = out.pocket_of_face[f] >= 0 ? out.pocket_of_face[f] : out.pocket_of_face[g];
      out.notches.push_back(notch);
    }
  }

  // Concavity of each notch: distance from its midpoint to its pocket's bridges, the
  // nearest bridge found through a box tree over the pocket's bridge facets (built when
  // a notch of the pocket first needs it). The result is the minimum over all of the
  // pocket's bridges; the margin only keeps rounding in box distances from pruning.
  s.facet_box.assign(num_facets, geometry::Aabb{});
  for (const int p : out.bridges) {
    for (int k = s.ft_start[p]; k < s.ft_start[p + 1]; ++k) {
      for (int c = 0; c < 3; ++c) s.facet_box[p].Extend(hull.mesh.corner(s.ft[k], c));
    }
  }
  if (stopped()) return false;
  constexpr int kUnbuilt = -2;
  constexpr std::size_t kStopPollNotches = 256;
  s.tree.Clear();
  s.pocket_root.assign(out.num_pockets, kUnbuilt);
  int all_bridges_root = kUnbuilt;
  const double margin = 1e-9 * diag;
  for (std::size_t i = 0; i < out.notches.size(); ++i) {
    if (i % kStopPollNotches == kStopPollNotches - 1 && stopped()) return false;
    Notch& notch = out.notches[i];
    const Eigen::Vector3d m = 0.5 * (mesh.vertices[notch.v0] + mesh.vertices[notch.v1]);
    int root = kUnbuilt;
    if (notch.pocket >= 0 && s.pb_start[notch.pocket + 1] > s.pb_start[notch.pocket]) {
      int& r = s.pocket_root[notch.pocket];
      if (r == kUnbuilt) {
        r = s.tree.Build(s.facet_box, s.pb.data() + s.pb_start[notch.pocket],
                         s.pb_start[notch.pocket + 1] - s.pb_start[notch.pocket]);
      }
      root = r;
    } else if (!out.bridges.empty()) {
      if (all_bridges_root == kUnbuilt) {
        all_bridges_root = s.tree.Build(s.facet_box, out.bridges.data(), static_cast<int>(out.bridges.size()));
      }
      root = all_bridges_root;
    } else {  // no bridge at all: distance to the hull boundary
      double d = std::numeric_limits<double>::infinity();
      for (const auto& pl : hull.planes) d = std::min(d, pl[3] - pl.head<3>().dot(m));
      notch.concavity = std::max(d, 0.0);
      continue;
    }
    notch.concavity = s.tree.Nearest(root, m, std::numeric_limits<double>::infinity(), margin,
                                     [&](int p, double best) {
                                       // The plane distance bounds the facet distance from below.
                                       const auto& pl = hull.planes[p];
                                       if (std::abs(pl[3] - pl.head<3>().dot(m)) >= best) return best;
                                       return DistanceToFacet(hull, s, p, m, best);
                                     });
  }
  out.order.resize(out.notches.size());
  std::iota(out.order.begin(), out.order.end(), 0);
  std::stable_sort(out.order.begin(), out.order.end(),
                   [&](int i, int j) { return out.notches[i].concavity > out.notches[j].concavity; });
  out.concavity = out.order.empty() ? 0.0 : out.notches[out.order[0]].concavity;
  return true;
}

void AnalyzeConcavity(const Mesh& mesh, const ConcavityOptions& options, ConcavityAnalysis& out) {
  std::string error;
  IMAP_CHECK_ARG(TryAnalyzeConcavity(mesh, options, out, &error), error);
}

ConcavityAnalysis AnalyzeConcavity(const Mesh& mesh, const ConcavityOptions& options) {
  ConcavityAnalysis out;
  AnalyzeConcavity(mesh, options, out);
  return out;
}

}  // namespace imap::decomposition
