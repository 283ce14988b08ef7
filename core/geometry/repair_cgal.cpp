// The only translation unit of the mesh repairs that includes CGAL (Polygon Mesh
// Processing, CGAL 5.5 user manual, chapter "Polygon Mesh Processing": sections
// "Orientation", "Combinatorial Repairing" and "Hole Filling").
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/border.h>
#include <CGAL/Polygon_mesh_processing/manifoldness.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orient_polygon_soup.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/repair.h>
#include <CGAL/Polygon_mesh_processing/repair_degeneracies.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/Polygon_mesh_processing/stitch_borders.h>
#include <CGAL/Polygon_mesh_processing/triangulate_hole.h>
#include <CGAL/Surface_mesh.h>
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <iterator>

#include "core/common/check.h"
#include "core/geometry/repair.h"

namespace imap::geometry {
namespace {

namespace PMP = CGAL::Polygon_mesh_processing;
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
using Polygon = std::array<std::size_t, 3>;

/// Sorted vertex triple of a face and whether its cyclic order is the sorted one.
struct FaceKey {
  std::array<std::size_t, 3> sorted;
  bool even;  ///< (a, b, c) is an even permutation of sorted
  std::size_t index;
};

FaceKey MakeKey(const Polygon& p, std::size_t index) {
  FaceKey k{{p[0], p[1], p[2]}, true, index};
  // Bubble sort of three with parity.
  auto& s = k.sorted;
  const auto order = [&k, &s](int i, int j) {
    if (s[i] > s[j]) {
      std::swap(s[i], s[j]);
      k.even = !k.even;
    }
  };
  order(0, 1);
  order(1, 2);
  order(0, 1);
  return k;
}

bool KeyLess(const FaceKey& a, const FaceKey& b) {
  return a.sorted != b.sorted ? a.sorted < b.sorted : a.index < b.index;
}

/// Polygon soup of the usable faces of `mesh`. Faces with an out-of-range index or a
/// non-finite corner are always dropped (nothing can be done with them); collapsed and
/// duplicate faces when `drop_degenerate`.
void BuildSoup(const Mesh& mesh, bool drop_degenerate, std::vector<Point>& points,
               std::vector<Polygon>& polygons, RepairReport& report) {
  const int nv = mesh.num_vertices();
  points.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  polygons.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    if (!((t.array() >= 0).all() && (t.array() < nv).all()) || !mesh.vertices[t[0]].allFinite() ||
        !mesh.vertices[t[1]].allFinite() || !mesh.vertices[t[2]].allFinite()) {
      ++report.dropped_invalid;
      continue;
    }
    if (drop_degenerate && (t[0] == t[1] || t[1] == t[2] || t[2] == t[0])) {
      ++report.dropped_degenerate;
      continue;
    }
    polygons.push_back({static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]),
                        static_cast<std::size_t>(t[2])});
  }
  if (!drop_degenerate) return;

  // Duplicates: a run of faces on the same three vertices. Opposite orientations pair up
  // into zero-thickness flaps and are removed together; what is left of one orientation
  // keeps a single copy.
  std::vector<FaceKey> keys;
  keys.reserve(polygons.size());
  for (std::size_t i = 0; i < polygons.size(); ++i) keys.push_back(MakeKey(polygons[i], i));
  std::sort(keys.begin(), keys.end(), KeyLess);
  std::vector<char> keep(polygons.size(), 1);
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i + 1;
    while (j < keys.size() && keys[j].sorted == keys[i].sorted) ++j;
    if (j - i > 1) {
      long even = 0;
      long odd = 0;
      for (std::size_t k = i; k < j; ++k) (keys[k].even ? even : odd) += 1;
      const bool keep_even = even > odd;  // the surplus orientation survives, once
      bool kept = false;
      for (std::size_t k = i; k < j; ++k) {
        const bool survivor = even != odd && keys[k].even == keep_even && !kept;
        if (survivor) {
          kept = true;
        } else {
          keep[keys[k].index] = 0;
          ++report.dropped_duplicate;
        }
      }
    }
    i = j;
  }
  std::size_t out = 0;
  for (std::size_t i = 0; i < polygons.size(); ++i) {
    if (keep[i]) polygons[out++] = polygons[i];
  }
  polygons.resize(out);
}

/// Faces of `result` whose orientation differs from the face of `input` on the same
/// original vertices (faces added by hole filling have no counterpart and are skipped).
int CountFlipped(const std::vector<Polygon>& input, const Mesh& result,
                 const std::vector<std::size_t>& original_of_vertex) {
  std::vector<FaceKey> keys;
  keys.reserve(input.size());
  for (std::size_t i = 0; i < input.size(); ++i) keys.push_back(MakeKey(input[i], i));
  std::sort(keys.begin(), keys.end(), KeyLess);
  int flipped = 0;
  for (const auto& t : result.triangles) {
    const Polygon p = {original_of_vertex[t[0]], original_of_vertex[t[1]], original_of_vertex[t[2]]};
    const FaceKey k = MakeKey(p, 0);
    const auto it = std::lower_bound(keys.begin(), keys.end(), k, KeyLess);
    if (it != keys.end() && it->sorted == k.sorted && it->even != k.even) ++flipped;
  }
  return flipped;
}

/// Index in the caller's vertex array of every vertex (copies share their original's).
using OriginalMap = SurfaceMesh::Property_map<SurfaceMesh::Vertex_index, std::size_t>;

Mesh ToMesh(const SurfaceMesh& sm, const OriginalMap& original,
            std::vector<std::size_t>& original_of_vertex) {
  Mesh mesh;
  std::vector<int> index(sm.number_of_vertices() + sm.number_of_removed_vertices(), -1);
  mesh.vertices.reserve(sm.number_of_vertices());
  original_of_vertex.clear();
  for (const auto v : sm.vertices()) {
    index[v.idx()] = mesh.num_vertices();
    const Point& p = sm.point(v);
    mesh.vertices.emplace_back(p.x(), p.y(), p.z());
    original_of_vertex.push_back(original[v]);
  }
  mesh.triangles.reserve(sm.number_of_faces());
  for (const auto f : sm.faces()) {
    Mesh::Triangle t;
    int k = 0;
    for (const auto v : CGAL::vertices_around_face(sm.halfedge(f), sm)) {
      if (k < 3) t[k] = index[v.idx()];
      ++k;
    }
    IMAP_DEMAND(k == 3);
    mesh.triangles.push_back(t);
  }
  return mesh;
}

}  // namespace

RepairReport RepairMesh(Mesh& mesh, const RepairOptions& options, const StopToken& stop) {
  IMAP_CHECK_ARG(options.max_hole_edges >= 3,
                 fmt::format("RepairOptions.max_hole_edges must be >= 3, got {}", options.max_hole_edges));
  RepairReport report;
  report.before = ValidateMesh(mesh);
  auto& actions = report.actions;
  if (report.before.issues.empty()) {
    report.after = report.before;
    actions.push_back("nothing to repair");
    return report;
  }
  // Polled between the steps and per hole (CGAL's steps themselves cannot be interrupted):
  // once it fires the mesh is left as it was.
  const auto stopped = [&] {
    if (!stop.stop_requested()) return false;
    report.stopped = true;
    report.after = report.before;
    actions.push_back("stopped before the repair was complete: mesh unchanged");
    return true;
  };

  std::vector<Point> points;
  std::vector<Polygon> polygons;
  BuildSoup(mesh, options.drop_degenerate, points, polygons, report);
  if (stopped()) return report;
  if (report.dropped_invalid > 0) {
    actions.push_back(fmt::format("dropped {} faces with an invalid index or a non-finite vertex",
                                  report.dropped_invalid));
  }
  if (report.dropped_degenerate > 0) {
    actions.push_back(fmt::format("dropped {} collapsed faces (repeated vertex index)", report.dropped_degenerate));
  }
  if (report.dropped_duplicate > 0) {
    actions.push_back(fmt::format("dropped {} duplicate faces", report.dropped_duplicate));
  }
  const std::vector<Polygon> input_polygons = polygons;  // for counting flips at the end
  // Faces that still repeat an index (drop_degenerate off) cannot enter a halfedge mesh.
  const bool has_collapsed = std::any_of(polygons.begin(), polygons.end(), [](const Polygon& p) {
    return p[0] == p[1] || p[1] == p[2] || p[2] == p[0];
  });

  const std::size_t num_points_in = points.size();
  bool halfedge_ok = !polygons.empty() && !has_collapsed;
  if (halfedge_ok && !PMP::is_polygon_soup_a_polygon_mesh(polygons)) {
    if (options.orient) {
      // Orients each connected set of faces consistently; where that is impossible
      // (non-manifold vertices or edges, Moebius-like strips) it duplicates points.
      PMP::orient_polygon_soup(points, polygons);
      if (stopped()) return report;
      report.split_non_manifold_vertices = static_cast<int>(points.size() - num_points_in);
      halfedge_ok = PMP::is_polygon_soup_a_polygon_mesh(polygons);
    } else {
      halfedge_ok = false;
    }
  }
  if (!halfedge_ok) {
    actions.push_back(polygons.empty() ? "no faces left: nothing more to repair"
                      : has_collapsed  ? "halfedge repairs skipped: collapsed faces kept (drop_degenerate is off)"
                                       : "halfedge repairs skipped: mesh is not a consistently oriented "
                                         "2-manifold and orient is off");
    Mesh result;
    result.vertices.reserve(points.size());
    for (const Point& p : points) result.vertices.emplace_back(p.x(), p.y(), p.z());
    for (const Polygon& p : polygons) {
      result.triangles.emplace_back(static_cast<int>(p[0]), static_cast<int>(p[1]), static_cast<int>(p[2]));
    }
    mesh = std::move(result);
    report.after = ValidateMesh(mesh);
    return report;
  }

  // Point index -> index in the caller's vertex array (copies made by orient_polygon_soup
  // are appended after the originals; the soup keeps no record of their source, so find
  // it by position among the original points of the faces that use the copy).
  std::vector<std::size_t> original_of_point(points.size());
  for (std::size_t i = 0; i < num_points_in; ++i) original_of_point[i] = i;
  if (points.size() > num_points_in) {
    std::vector<std::pair<Point, std::size_t>> by_position;
    by_position.reserve(num_points_in);
    for (std::size_t i = 0; i < num_points_in; ++i) by_position.emplace_back(points[i], i);
    std::sort(by_position.begin(), by_position.end(),
              [](const auto& a, const auto& b) { return a.first < b.first || (a.first == b.first && a.second < b.second); });
    for (std::size_t i = num_points_in; i < points.size(); ++i) {
      const auto it = std::lower_bound(by_position.begin(), by_position.end(), std::make_pair(points[i], std::size_t{0}),
                                       [](const auto& a, const auto& b) { return a.first < b.first; });
      original_of_point[i] = it != by_position.end() && it->first == points[i] ? it->second : i;
    }
  }
  if (report.split_non_manifold_vertices > 0) {
    actions.push_back(fmt::format("split non-manifold vertices/edges: {} vertex copies added",
                                  report.split_non_manifold_vertices));
  }

  if (stopped()) return report;
  SurfaceMesh sm;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, sm);
  // The conversion adds one vertex per point, in order, isolated ones included.
  IMAP_DEMAND(sm.number_of_vertices() == points.size());
  OriginalMap original = sm.add_property_map<SurfaceMesh::Vertex_index, std::size_t>("v:imap_original", 0).first;
  for (const auto v : sm.vertices()) original[v] = original_of_point[v.idx()];
  const std::size_t isolated = PMP::remove_isolated_vertices(sm);
  if (isolated > 0) actions.push_back(fmt::format("removed {} unreferenced vertices", isolated));

  if (options.split_non_manifold) {
    std::vector<std::vector<SurfaceMesh::Vertex_index>> copies;
    const std::size_t n = PMP::duplicate_non_manifold_vertices(sm, CGAL::parameters::output_iterator(std::back_inserter(copies)));
    if (n > 0) {
      int added = 0;
      for (const auto& c : copies) {
        added += static_cast<int>(c.size()) - 1;
        for (std::size_t i = 1; i < c.size(); ++i) original[c[i]] = original[c[0]];
      }
      report.split_non_manifold_vertices += added;
      actions.push_back(fmt::format("split {} non-manifold vertices ({} copies)", n, added));
    }
  }
  if (stopped()) return report;
  if (options.stitch_borders && !CGAL::is_closed(sm)) {
    report.stitched_edges = static_cast<int>(PMP::stitch_borders(sm));
    if (report.stitched_edges > 0) {
      actions.push_back(fmt::format("stitched {} pairs of coincident boundary edges", report.stitched_edges));
    }
  }
  if (stopped()) return report;
  if (options.drop_degenerate) {
    const auto count_degenerate = [&sm] {
      int n = 0;
      for (const auto f : sm.faces()) n += PMP::is_degenerate_triangle_face(f, sm) ? 1 : 0;
      return n;
    };
    const int degenerate = count_degenerate();
    if (degenerate > 0) {
      // Collapses or flips edges, so a fixed face is not necessarily a removed one.
      PMP::remove_degenerate_faces(sm);
      sm.collect_garbage();
      const int fixed = degenerate - count_degenerate();
      report.dropped_degenerate += fixed;
      actions.push_back(fmt::format("removed {} of {} zero-area faces (edge collapses and flips)", fixed, degenerate));
    }
  }
  if (stopped()) return report;
  if (options.fill_holes && !CGAL::is_closed(sm)) {
    std::vector<SurfaceMesh::Halfedge_index> holes;
    PMP::extract_boundary_cycles(sm, std::back_inserter(holes));
    int skipped = 0;
    for (const auto h : holes) {
      if (stopped()) return report;
      int edges = 0;
      for (const auto e : CGAL::halfedges_around_face(h, sm)) {
        (void)e;
        ++edges;
      }
      if (edges > options.max_hole_edges) {
        ++skipped;
        continue;
      }
      std::vector<SurfaceMesh::Face_index> patch;
      PMP::triangulate_hole(sm, h, std::back_inserter(patch));
      if (!patch.empty()) {
        ++report.filled_holes;
        report.added_faces += static_cast<int>(patch.size());
      }
    }
    if (report.filled_holes > 0) {
      actions.push_back(fmt::format("filled {} holes with {} faces", report.filled_holes, report.added_faces));
    }
    if (skipped > 0) {
      actions.push_back(fmt::format("left {} holes with more than {} edges open", skipped, options.max_hole_edges));
    }
  }
  if (stopped()) return report;
  if (options.outward && CGAL::is_closed(sm) && sm.number_of_faces() > 0) {
    // Volume before and after tells whether the orientation was reversed overall.
    const auto volume = [&sm] { return PMP::volume(sm); };
    const double v0 = volume();
    PMP::orient_to_bound_a_volume(sm);
    const double v1 = volume();
    report.inverted = v0 < 0.0 && v1 > 0.0;
    if (v0 != v1) actions.push_back("reoriented components to bound a volume (outward normals)");
  }

  if (stopped()) return report;
  sm.collect_garbage();
  std::vector<std::size_t> original_of_vertex;
  Mesh result = ToMesh(sm, original, original_of_vertex);
  report.flipped_faces = CountFlipped(input_polygons, result, original_of_vertex);
  if (report.flipped_faces > 0) actions.push_back(fmt::format("flipped {} faces", report.flipped_faces));
  mesh = std::move(result);
  report.after = ValidateMesh(mesh);
  return report;
}

}  // namespace imap::geometry
