// Inspect {"object": <object spec>, "density": 1}: validation (core/geometry/validation.h),
// mass properties (Mirtich 1996, thesis 3.2.2) and convex hull of the object, all in the
// world frame (the spec's scale and pose applied).
#include <fmt/format.h>

#include <cmath>

#include "core/geometry/hull.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/validation.h"
#include "protocol/types/inspect.h"
#include "server/handlers/object_resolver.h"
#include "server/request_context.h"
#include "server/rpc_error.h"

namespace imap::server::handlers {

namespace {
using nlohmann::json;
using Clock = std::chrono::steady_clock;

protocol::Vec3 Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
protocol::Mat3 Mat(const Eigen::Matrix3d& m) {
  protocol::Mat3 rows;
  for (int r = 0; r < 3; ++r) rows[r] = {m(r, 0), m(r, 1), m(r, 2)};
  return rows;
}
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }
}  // namespace

json HandleInspect(RequestContext& ctx) {
  const auto t0 = Clock::now();
  const protocol::InspectRequest request = protocol::DecodeInspectRequest(ctx.params);
  const double density = request.density.value_or(1.0);
  ThrowIfStopped(ctx.stop);

  const ResolvedObject object = ResolveObject(request.object, ctx.server, "params.object", &ctx.stop);
  const geometry::Mesh& mesh = object.mesh_W;
  const auto t_load = Clock::now();
  ThrowIfStopped(ctx.stop);

  const geometry::MeshReport report = geometry::ValidateMesh(mesh);
  const auto t_validate = Clock::now();
  ThrowIfStopped(ctx.stop);

  protocol::InspectResult result;
  result.closed = report.closed;
  result.oriented = report.oriented;
  result.outward = report.outward;
  result.components = report.components;
  if (report.genus) result.genus = *report.genus;
  result.triangles = report.num_triangles;
  result.vertices = report.num_vertices;
  result.bbox = {Vec(report.bbox.min), Vec(report.bbox.max)};
  result.signed_volume = report.signed_volume;
  result.density = density;
  result.issues = report.issues;

  // Mass properties are exact only for a closed, outward surface: otherwise null + an issue.
  if (report.IsSolid()) {
    const geometry::MassProperties mp = geometry::CalcMassProperties(mesh, density);
    result.volume = mp.volume;
    result.mass = mp.mass;
    result.center_of_mass = Vec(mp.center_of_mass);
    result.inertia = Mat(mp.inertia);
    result.principal_moments = Vec(mp.principal_moments);
    result.principal_axes = Mat(mp.principal_axes);
  } else {
    result.issues.push_back("mass properties not computed: the mesh is not a closed, outward-oriented solid");
  }
  const auto t_mass = Clock::now();
  ThrowIfStopped(ctx.stop);

  // Hull of the referenced, finite vertices; a flat or tiny point set has no volume.
  std::vector<Eigen::Vector3d> points;
  {
    std::vector<char> used(mesh.vertices.size(), 0);
    for (const auto& t : mesh.triangles)
      for (int k = 0; k < 3; ++k)
        if (t[k] >= 0 && t[k] < mesh.num_vertices()) used[t[k]] = 1;
    for (std::size_t v = 0; v < used.size(); ++v)
      if (used[v] && mesh.vertices[v].allFinite()) points.push_back(mesh.vertices[v]);
  }
  const Eigen::Vector3d extent = report.bbox.size();
  const double diag = extent.norm();
  if (points.size() >= 4 && diag > 0.0 && extent.minCoeff() > 1e-9 * diag) {
    // abs(): the hull's orientation convention must not leak into a volume.
    result.hull_volume = std::abs(geometry::CalcConvexHull(points).volume);
  } else {
    result.hull_volume = 0.0;
    result.issues.push_back(fmt::format("convex hull is flat: {} points, bbox extents ({:.3g}, {:.3g}, {:.3g}) m",
                                        points.size(), extent.x(), extent.y(), extent.z()));
  }
  const auto t_hull = Clock::now();
  result.source = object.source;
  result.stats = {Ms(t0, t_hull), Ms(t0, t_load), Ms(t_load, t_validate), Ms(t_validate, t_mass), Ms(t_mass, t_hull)};
  return protocol::Encode(result);
}

}  // namespace imap::server::handlers
