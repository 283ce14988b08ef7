// The only translation unit of the decomposition that includes CGAL (CGAL 5.5 user
// manual, "3D Boolean Operations on Nef Polyhedra", section "Convex Decomposition").
//
// GCC 12 at -O2 with the sanitizers (IMAP_SANITIZE) reports a false
// -Wmaybe-uninitialized inside CGAL's Epic_converter (std::make_pair(Direction_3(),
// false)); the code is CGAL's, so the warning is silenced for this file only. It must
// precede every include: the diagnostic is attributed to <bits/stl_pair.h>.
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Nef_polyhedron_3.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polyhedron_3.h>
#include <CGAL/convex_decomposition_3.h>
#include <fmt/format.h>

#include <array>
#include <chrono>
#include <map>
#include <vector>

#include "core/common/check.h"
#include "core/decomposition/concavity.h"
#include "core/decomposition/exact.h"
#include "core/decomposition/part_util.h"
#include "core/geometry/mass_properties.h"

namespace imap::decomposition {
namespace {

using Kernel = CGAL::Exact_predicates_exact_constructions_kernel;
using Polyhedron = CGAL::Polyhedron_3<Kernel>;
using Nef = CGAL::Nef_polyhedron_3<Kernel>;

Polyhedron ToPolyhedron(const geometry::Mesh& mesh) {
  std::vector<Kernel::Point_3> points;
  points.reserve(mesh.vertices.size());
  for (const auto& v : mesh.vertices) points.emplace_back(v.x(), v.y(), v.z());
  std::vector<std::array<std::size_t, 3>> polygons;
  polygons.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) {
    polygons.push_back({static_cast<std::size_t>(t[0]), static_cast<std::size_t>(t[1]),
                        static_cast<std::size_t>(t[2])});
  }
  Polyhedron polyhedron;
  CGAL::Polygon_mesh_processing::polygon_soup_to_polygon_mesh(points, polygons, polyhedron);
  return polyhedron;
}

/// A convex CGAL polyhedron as a fan-triangulated Mesh (its faces are convex).
geometry::Mesh ToMesh(const Polyhedron& p) {
  geometry::Mesh mesh;
  std::map<Polyhedron::Vertex_const_handle, int> index;
  for (auto v = p.vertices_begin(); v != p.vertices_end(); ++v) {
    index[v] = mesh.num_vertices();
    const auto& q = v->point();
    mesh.vertices.emplace_back(CGAL::to_double(q.x()), CGAL::to_double(q.y()), CGAL::to_double(q.z()));
  }
  for (auto f = p.facets_begin(); f != p.facets_end(); ++f) {
    std::vector<int> loop;
    auto h = f->facet_begin();
    do {
      loop.push_back(index[h->vertex()]);
    } while (++h != f->facet_begin());
    for (std::size_t k = 1; k + 1 < loop.size(); ++k) mesh.triangles.emplace_back(loop[0], loop[k], loop[k + 1]);
  }
  if (geometry::CalcSignedVolume(mesh) < 0.0) mesh.FlipOrientation();
  return mesh;
}

}  // namespace

DecompositionResult DecomposeExact(const geometry::Mesh& solid, const ExactOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  IMAP_CHECK_ARG(options.max_triangles >= 4,
                 fmt::format("exact.max_triangles must be >= 4, got {}", options.max_triangles));
  IMAP_CHECK_ARG(solid.num_triangles() <= options.max_triangles,
                 fmt::format("exact decomposition refused: the mesh has {} triangles, more than "
                             "exact.max_triangles = {} (Nef polyhedra in exact arithmetic would take minutes); "
                             "use method acd or iad, or simplify the mesh",
                             solid.num_triangles(), options.max_triangles));
  internal::CheckSolid(solid, "DecomposeExact");
  DecompositionResult result;
  result.method = Method::kExact;
  const double volume = geometry::CalcSignedVolume(solid);
  result.stats.input_volume = volume;
  const int root = internal::AddNode(result, -1, 0, volume, 0.0, solid.num_triangles());

  Polyhedron polyhedron = ToPolyhedron(solid);
  IMAP_CHECK_ARG(polyhedron.is_closed(), "DecomposeExact: CGAL could not build a closed polyhedron from the mesh");
  Nef nef(polyhedron);
  CGAL::convex_decomposition_3(nef);
  ConcavityAnalysis analysis;
  // Volume 0 is the outer (unbounded) volume; the marked ones are the convex pieces.
  for (auto ci = ++nef.volumes_begin(); ci != nef.volumes_end(); ++ci) {
    if (!ci->mark()) continue;
    Polyhedron piece;
    nef.convert_inner_shell_to_polyhedron(ci->shells_begin(), piece);
    Part part;
    part.mesh = ToMesh(piece);
    part.volume = geometry::CalcSignedVolume(part.mesh);
    // Flat shells (zero volume after rounding to double) hold no material.
    if (part.mesh.empty() || !(part.volume > 1e-12 * volume)) continue;
    AnalyzeConcavity(part.mesh, {}, analysis);
    ++result.stats.hulls;
    part.hull_volume = analysis.hull.volume;
    part.concavity = analysis.concavity;
    result.stats.max_concavity = std::max(result.stats.max_concavity, part.concavity);
    const int node = internal::AddNode(result, root, 0, part.volume, part.concavity, part.mesh.num_triangles());
    internal::AddLeaf(result, node, std::move(part));
  }
  result.stats.cuts = static_cast<int>(result.parts.size()) - 1;
  result.stop_reason = StopReason::kConverged;
  result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace imap::decomposition
