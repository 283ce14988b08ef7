// Inspect {"object": <object spec>, "density": 1}: validation (core/geometry/validation.h),
// mass properties (Mirtich 1996, thesis 3.2.2) and convex hull of the object, all in the
// world frame (the spec's scale and pose applied).
#include <fmt/format.h>

#include <cmath>

#include "core/geometry/hull.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/validation.h"
#include "protocol/params.h"
#include "server/handlers/object_resolver.h"
#include "server/request_context.h"
#include "server/rpc_error.h"

namespace imap::server::handlers {

namespace {
using nlohmann::json;
using Clock = std::chrono::steady_clock;

json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }
json Mat(const Eigen::Matrix3d& m) {
  json rows = json::array();
  for (int r = 0; r < 3; ++r) rows.push_back(json::array({m(r, 0), m(r, 1), m(r, 2)}));
  return rows;
}
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }
}  // namespace

json HandleInspect(RequestContext& ctx) {
  const auto t0 = Clock::now();
  const json& params = protocol::RequireObject(ctx.params, "params");
  const protocol::ObjectSpec spec =
      protocol::ParseObjectSpec(protocol::RequireMember(params, "params", "object"), "params.object");
  const double density = protocol::GetPositiveNumberOr(params, "params", "density", 1.0);
  ThrowIfStopped(ctx.stop);

  const ResolvedObject object = ResolveObject(spec, ctx.server, "params.object", &ctx.stop);
  const geometry::Mesh& mesh = object.mesh_W;
  const auto t_load = Clock::now();
  ThrowIfStopped(ctx.stop);

  const geometry::MeshReport report = geometry::ValidateMesh(mesh);
  const auto t_validate = Clock::now();
  ThrowIfStopped(ctx.stop);

  json result{
      {"closed", report.closed},
      {"oriented", report.oriented},
      {"outward", report.outward},
      {"components", report.components},
      {"genus", report.genus ? json(*report.genus) : json(nullptr)},
      {"triangles", report.num_triangles},
      {"vertices", report.num_vertices},
      {"bbox", {{"min", Vec(report.bbox.min)}, {"max", Vec(report.bbox.max)}}},
      {"signed_volume", report.signed_volume},
      {"density", density},
  };
  std::vector<std::string> issues = report.issues;

  // Mass properties are exact only for a closed, outward surface: otherwise null + an issue.
  if (report.IsSolid()) {
    const geometry::MassProperties mp = geometry::CalcMassProperties(mesh, density);
    result["volume"] = mp.volume;
    result["mass"] = mp.mass;
    result["center_of_mass"] = Vec(mp.center_of_mass);
    result["inertia"] = Mat(mp.inertia);
    result["principal_moments"] = Vec(mp.principal_moments);
    result["principal_axes"] = Mat(mp.principal_axes);
  } else {
    for (const char* key : {"volume", "mass", "center_of_mass", "inertia", "principal_moments", "principal_axes"})
      result[key] = nullptr;
    issues.push_back("mass properties not computed: the mesh is not a closed, outward-oriented solid");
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
    result["hull_volume"] = std::abs(geometry::CalcConvexHull(points).volume);
  } else {
    result["hull_volume"] = 0.0;
    issues.push_back(fmt::format("convex hull is flat: {} points, bbox extents ({:.3g}, {:.3g}, {:.3g}) m",
                                 points.size(), extent.x(), extent.y(), extent.z()));
  }
  const auto t_hull = Clock::now();
  result["issues"] = issues;
  result["source"] = object.source;
  result["stats"] = {{"elapsed_ms", Ms(t0, t_hull)},
                     {"load_ms", Ms(t0, t_load)},
                     {"validate_ms", Ms(t_load, t_validate)},
                     {"mass_ms", Ms(t_validate, t_mass)},
                     {"hull_ms", Ms(t_mass, t_hull)}};
  return result;
}

}  // namespace imap::server::handlers
