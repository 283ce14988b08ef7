#include "core/tasks/stable_placements.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/geometry/hull.h"
#include "core/geometry/mass_properties.h"

namespace imap::tasks {

using Eigen::Isometry3d;
using Eigen::Vector2d;
using Eigen::Vector3d;

namespace {

double Cross(const Vector2d& o, const Vector2d& a, const Vector2d& b) {
  return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
}

/// Andrew's monotone chain; counter-clockwise, collinear points dropped.
std::vector<Vector2d> ConvexHull2d(std::vector<Vector2d> p) {
  std::sort(p.begin(), p.end(),
            [](const Vector2d& a, const Vector2d& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  p.erase(std::unique(p.begin(), p.end()), p.end());
  if (p.size() < 3) return p;
  std::vector<Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && Cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

/// Signed distance from p to the boundary of a convex CCW polygon (> 0 inside).
double InsideMargin(const std::vector<Vector2d>& poly, const Vector2d& p) {
  if (poly.size() < 3) return -std::numeric_limits<double>::infinity();
  double m = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vector2d& a = poly[i];
    const Vector2d& b = poly[(i + 1) % poly.size()];
    const Vector2d e = b - a;
    const double len = e.norm();
    if (len <= 0.0) continue;
    m = std::min(m, (e.x() * (p.y() - a.y()) - e.y() * (p.x() - a.x())) / len);
  }
  return m;
}

/// The rotation taking unit vector n to -z: the smallest one (Rodrigues) when n points down,
/// else that one after a half turn about x; exact to rounding for every n.
Eigen::Matrix3d RotationToDown(const Vector3d& n) {
  const bool up = n.z() > 0.0;
  const Eigen::Matrix3d flip = up ? Eigen::Matrix3d(Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal())
                                  : Eigen::Matrix3d::Identity();
  const Vector3d m = flip * n;  // m.z() <= 0
  const Vector3d t = -Vector3d::UnitZ();
  const Vector3d v = m.cross(t);
  const double c = m.dot(t);  // >= 0
  Eigen::Matrix3d K;
  K << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return (Eigen::Matrix3d::Identity() + K + K * K / (1.0 + c)) * flip;
}

/// Whether the vertical through the COM of the posed mesh meets the mesh's surface above the
/// COM but not between the surface and the COM (a container on its rim: the COM hangs over the
/// opening). Ray-triangle tests (Moller-Trumbore) against every triangle.
bool IsOverOpening(const geometry::Mesh& mesh_O, const RestingPose& pose, const Vector3d& p_OC_O) {
  // In S: the ray from (p_SC_xy, 0) straight up.
  const Isometry3d X = pose.X_SO();
  const Vector3d origin(pose.p_SC_xy.x(), pose.p_SC_xy.y(), 0.0);
  const double h = (X * p_OC_O).z();
  bool above = false;
  for (const auto& tri : mesh_O.triangles) {
    const Vector3d a = X * mesh_O.vertices[static_cast<std::size_t>(tri[0])];
    const Vector3d b = X * mesh_O.vertices[static_cast<std::size_t>(tri[1])];
    const Vector3d c = X * mesh_O.vertices[static_cast<std::size_t>(tri[2])];
    // Quick reject in x, y.
    if (std::max({a.x(), b.x(), c.x()}) < origin.x() || std::min({a.x(), b.x(), c.x()}) > origin.x() ||
        std::max({a.y(), b.y(), c.y()}) < origin.y() || std::min({a.y(), b.y(), c.y()}) > origin.y())
      continue;
    const Vector2d e1 = (b - a).head<2>(), e2 = (c - a).head<2>(), q = (origin - a).head<2>();
    const double det = e1.x() * e2.y() - e1.y() * e2.x();
    if (det == 0.0) continue;
    const double u = (q.x() * e2.y() - q.y() * e2.x()) / det;
    const double v = (e1.x() * q.y() - e1.y() * q.x()) / det;
    if (u < 0.0 || v < 0.0 || u + v > 1.0) continue;
    const double z = a.z() + u * (b.z() - a.z()) + v * (c.z() - a.z());
    if (z <= h) return false;
    above = true;
  }
  return above;
}

}  // namespace

Isometry3d RestingPose::X_SO() const {
  Isometry3d X = Isometry3d::Identity();
  X.linear() = R_SO;
  X.translation() = Vector3d(0.0, 0.0, z_SO);
  return X;
}

std::vector<RestingPose> CalcRestingPoses(const geometry::Mesh& mesh_O, const Vector3d& p_OC_O,
                                          const RestingPoseOptions& options) {
  IMAP_CHECK_ARG(std::isfinite(options.min_margin) && options.min_margin >= 0.0,
                 fmt::format("CalcRestingPoses: min_margin must be finite and >= 0, got {}", options.min_margin));
  IMAP_CHECK_ARG(options.angle_tolerance >= 0.0 && options.angle_tolerance <= M_PI / 4,
                 fmt::format("CalcRestingPoses: angle_tolerance must be in [0, pi/4] rad, got {}",
                             options.angle_tolerance));
  IMAP_CHECK_ARG(options.distance_tolerance >= 0.0 && options.distance_tolerance <= 0.1,
                 fmt::format("CalcRestingPoses: distance_tolerance must be in [0, 0.1] (of the object's size), got {}",
                             options.distance_tolerance));
  IMAP_CHECK_ARG(p_OC_O.allFinite(), "CalcRestingPoses: centre of mass is not finite");
  // The hull of the vertices the triangles use (the mesh-face map of the mesh overload is not
  // needed here).
  IMAP_CHECK_ARG(!mesh_O.triangles.empty(), "CalcRestingPoses: the mesh has no triangles");
  std::vector<char> used(mesh_O.vertices.size(), 0);
  for (const auto& tri : mesh_O.triangles)
    for (int k = 0; k < 3; ++k) {
      IMAP_CHECK_ARG(tri[k] >= 0 && static_cast<std::size_t>(tri[k]) < mesh_O.vertices.size(),
                     fmt::format("CalcRestingPoses: triangle vertex index {} out of range", tri[k]));
      used[static_cast<std::size_t>(tri[k])] = 1;
    }
  std::vector<Vector3d> points;
  for (std::size_t i = 0; i < used.size(); ++i)
    if (used[i]) points.push_back(mesh_O.vertices[i]);
  const geometry::ConvexHull hull = geometry::CalcConvexHull(points);
  const std::size_t nf = hull.planes.size();
  const geometry::Mesh& hm = hull.mesh;

  // Per planar facet: its area and vertices; facet adjacency across hull edges.
  std::vector<double> area(nf, 0.0);
  std::vector<Vector3d> moment(nf, Vector3d::Zero());  // area * centroid
  std::vector<std::vector<int>> facet_vertices(nf);
  std::vector<std::pair<std::pair<int, int>, int>> edge_facet;  // (sorted vertex pair, facet)
  for (std::size_t t = 0; t < hm.triangles.size(); ++t) {
    const auto f = static_cast<std::size_t>(hull.facet_of_triangle[t]);
    const Eigen::Vector3i& tri = hm.triangles[t];
    const Vector3d& a = hm.vertices[static_cast<std::size_t>(tri[0])];
    const Vector3d& b = hm.vertices[static_cast<std::size_t>(tri[1])];
    const Vector3d& c = hm.vertices[static_cast<std::size_t>(tri[2])];
    const double at = 0.5 * (b - a).cross(c - a).norm();
    area[f] += at;
    moment[f] += at * (a + b + c) / 3.0;
    for (int k = 0; k < 3; ++k) {
      facet_vertices[f].push_back(tri[k]);
      const int u = tri[k], v = tri[(k + 1) % 3];
      edge_facet.push_back({{std::min(u, v), std::max(u, v)}, static_cast<int>(f)});
    }
  }
  std::sort(edge_facet.begin(), edge_facet.end());
  std::vector<std::vector<int>> neighbours(nf);
  for (std::size_t i = 0, j = 0; i < edge_facet.size(); i = j) {
    while (j < edge_facet.size() && edge_facet[j].first == edge_facet[i].first) ++j;
    for (std::size_t x = i; x < j; ++x)
      for (std::size_t y = i; y < j; ++y) {
        const int f = edge_facet[x].second, g = edge_facet[y].second;
        if (f != g) neighbours[static_cast<std::size_t>(f)].push_back(g);
      }
  }
  for (std::size_t f = 0; f < nf; ++f) {
    std::vector<int>& fv = facet_vertices[f];
    std::sort(fv.begin(), fv.end());
    fv.erase(std::unique(fv.begin(), fv.end()), fv.end());
    std::vector<int>& nb = neighbours[f];
    std::sort(nb.begin(), nb.end());
    nb.erase(std::unique(nb.begin(), nb.end()), nb.end());
  }

  // Clusters grown from the largest unassigned facet over edge-connected facets near the
  // cluster's mean plane.
  Vector3d lo = hm.vertices.front(), hi = hm.vertices.front();
  for (const Vector3d& v : hm.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const double distance_tol = options.distance_tolerance * (hi - lo).norm();
  const double cos_tol = std::cos(options.angle_tolerance);
  std::vector<int> order(nf);
  for (std::size_t f = 0; f < nf; ++f) order[f] = static_cast<int>(f);
  std::stable_sort(order.begin(), order.end(),
                   [&](int x, int y) { return area[static_cast<std::size_t>(x)] > area[static_cast<std::size_t>(y)]; });
  std::vector<char> assigned(nf, 0);
  std::vector<RestingPose> poses;
  for (int seed : order) {
    if (assigned[static_cast<std::size_t>(seed)]) continue;
    // The cluster's area-weighted mean normal and centroid, updated as facets join.
    Vector3d sum_n = area[static_cast<std::size_t>(seed)] * hull.planes[static_cast<std::size_t>(seed)].head<3>();
    Vector3d sum_c = moment[static_cast<std::size_t>(seed)];
    double sum_a = area[static_cast<std::size_t>(seed)];
    auto joins = [&](int f) {
      const Vector3d n_c = sum_n.normalized();
      if (!(hull.planes[static_cast<std::size_t>(f)].head<3>().dot(n_c) >= cos_tol)) return false;
      const Vector3d c = sum_c / sum_a;
      for (int v : facet_vertices[static_cast<std::size_t>(f)])
        if (!(std::abs(n_c.dot(hm.vertices[static_cast<std::size_t>(v)] - c)) <= distance_tol)) return false;
      return true;
    };
    std::vector<int> cluster{seed};
    assigned[static_cast<std::size_t>(seed)] = 1;
    for (std::size_t i = 0; i < cluster.size(); ++i) {
      for (int g : neighbours[static_cast<std::size_t>(cluster[i])]) {
        if (assigned[static_cast<std::size_t>(g)] || !joins(g)) continue;
        assigned[static_cast<std::size_t>(g)] = 1;
        cluster.push_back(g);
        const auto gi = static_cast<std::size_t>(g);
        sum_n += area[gi] * hull.planes[gi].head<3>();
        sum_c += moment[gi];
        sum_a += area[gi];
      }
    }
    const Vector3d n = sum_n.norm() > 0.0 ? Vector3d(sum_n.normalized())
                                          : Vector3d(hull.planes[static_cast<std::size_t>(seed)].head<3>());
    RestingPose pose;
    pose.n_O = n;
    pose.R_SO = RotationToDown(n);
    std::vector<Vector2d> pts;
    for (int f : cluster)
      for (int v : facet_vertices[static_cast<std::size_t>(f)])
        pts.push_back((pose.R_SO * hm.vertices[static_cast<std::size_t>(v)]).head<2>());
    pose.polygon_S = ConvexHull2d(std::move(pts));
    const Vector3d c_S = pose.R_SO * p_OC_O;
    pose.p_SC_xy = c_S.head<2>();
    pose.margin = InsideMargin(pose.polygon_S, pose.p_SC_xy);
    if (!(pose.margin >= options.min_margin) || pose.margin <= 0.0) continue;
    // Lowest point of the whole mesh (not only the hull) defines the height, so the posed mesh
    // touches the surface exactly.
    double min_z = std::numeric_limits<double>::infinity();
    for (const Vector3d& v : mesh_O.vertices) min_z = std::min(min_z, (pose.R_SO * v).z());
    pose.z_SO = -min_z;
    pose.com_height = c_S.z() + pose.z_SO;
    if (!(pose.com_height > 0.0)) continue;
    pose.stability = pose.margin / pose.com_height;
    pose.over_opening = IsOverOpening(mesh_O, pose, p_OC_O);
    poses.push_back(std::move(pose));
  }
  std::stable_sort(poses.begin(), poses.end(), [](const RestingPose& a, const RestingPose& b) {
    if (a.over_opening != b.over_opening) return !a.over_opening;
    if (a.stability != b.stability) return a.stability > b.stability;
    if (a.margin != b.margin) return a.margin > b.margin;
    return a.com_height < b.com_height;
  });
  return poses;
}

std::vector<RestingPose> CalcRestingPoses(const geometry::Mesh& mesh_O, const RestingPoseOptions& options) {
  const geometry::MassProperties mp = geometry::CalcMassProperties(mesh_O, 1.0);
  return CalcRestingPoses(mesh_O, mp.center_of_mass, options);
}

int FindRestingPose(const std::vector<RestingPose>& poses, const Eigen::Isometry3d& X_WO, double max_angle) {
  const Eigen::Vector3d down_O = X_WO.linear().transpose() * -Eigen::Vector3d::UnitZ();
  int best = -1;
  double best_cos = std::cos(max_angle);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const double c = poses[i].n_O.dot(down_O);
    if (c > best_cos || (best < 0 && c >= best_cos)) {
      best = static_cast<int>(i);
      best_cos = c;
    }
  }
  return best;
}

Isometry3d CalcPlacementPose(const RestingPose& pose, const scene::Support& support, double x, double y, double yaw) {
  Isometry3d X_WO = Isometry3d::Identity();
  X_WO.linear() = Eigen::AngleAxisd(yaw, Vector3d::UnitZ()).toRotationMatrix() * pose.R_SO;
  X_WO.translation() = Vector3d(x, y, support.height + pose.z_SO);
  return X_WO;
}

bool PolygonContains(const std::vector<Vector2d>& polygon, const Vector2d& p) {
  const std::size_t n = polygon.size();
  if (n < 3) return false;
  bool inside = false;
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Vector2d& a = polygon[i];
    const Vector2d& b = polygon[j];
    // On the edge a-b: boundary counts as inside.
    const Vector2d e = b - a;
    const double cross = e.x() * (p.y() - a.y()) - e.y() * (p.x() - a.x());
    const double dot = (p - a).dot(e);
    if (std::abs(cross) <= 1e-12 * std::max(1.0, e.squaredNorm()) && dot >= 0.0 && dot <= e.squaredNorm()) return true;
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) {
      inside = !inside;
    }
  }
  return inside;
}

PlacementCheck CheckPlacement(const scene::SceneModel& scene, const scene::SceneState& state, int object, int support,
                              const RestingPose& pose, const Isometry3d& X_WO, const PlacementOptions& options,
                              scene::CollisionData& data) {
  IMAP_CHECK_ARG(
      support >= 0 && support < static_cast<int>(scene.supports().size()),
      fmt::format("CheckPlacement: support index {} out of range [0, {})", support, scene.supports().size()));
  IMAP_CHECK_ARG(object >= 0 && object < static_cast<int>(scene.objects().size()),
                 fmt::format("CheckPlacement: object index {} out of range [0, {})", object, scene.objects().size()));
  const scene::Support& s = scene.supports()[static_cast<std::size_t>(support)];
  // The contact polygon (and with it the COM projection, inside it by the margin) on the support.
  // X_WO's rotation is Rz(yaw) * R_SO: the yaw part acts on the polygon in S.
  const Eigen::Matrix2d R_yaw = (X_WO.linear() * pose.R_SO.transpose()).topLeftCorner<2, 2>();
  const Vector2d p_xy = X_WO.translation().head<2>();
  for (const Vector2d& v : pose.polygon_S) {
    if (!s.Contains(p_xy + R_yaw * v)) return PlacementCheck::kOutsideSupport;
  }
  if (!s.Contains(p_xy + R_yaw * pose.p_SC_xy)) return PlacementCheck::kOutsideSupport;
  if (!options.region_W.empty() && !PolygonContains(options.region_W, p_xy)) return PlacementCheck::kOutsideRegion;
  const int body = s.body.empty() ? -1 : scene.FindEnvironmentBody(s.body).value_or(-1);
  if (scene::IsObjectInCollision(scene, state, object, X_WO, data, body)) return PlacementCheck::kInCollision;
  if (options.clearance > 0.0) {
    Isometry3d X_lift = X_WO;
    X_lift.translation().z() += options.clearance;
    if (scene::IsObjectInCollision(scene, state, object, X_lift, data, -1)) return PlacementCheck::kInCollision;
  }
  return PlacementCheck::kValid;
}

PlacementResult SamplePlacements(const scene::SceneModel& scene, const scene::SceneState& state, int object,
                                 int support, const std::vector<RestingPose>& poses, const PlacementOptions& options,
                                 scene::CollisionData& data) {
  IMAP_CHECK_ARG(
      support >= 0 && support < static_cast<int>(scene.supports().size()),
      fmt::format("SamplePlacements: support index {} out of range [0, {})", support, scene.supports().size()));
  IMAP_CHECK_ARG(!poses.empty(), "SamplePlacements: no resting poses given");
  IMAP_CHECK_ARG(options.count >= 1, fmt::format("SamplePlacements: count must be >= 1, got {}", options.count));
  IMAP_CHECK_ARG(options.max_samples >= 1,
                 fmt::format("SamplePlacements: max_samples must be >= 1, got {}", options.max_samples));
  std::vector<int> use = options.resting;
  if (use.empty()) {
    for (int i = 0; i < static_cast<int>(poses.size()); ++i) use.push_back(i);
  }
  for (int i : use) {
    IMAP_CHECK_ARG(i >= 0 && i < static_cast<int>(poses.size()),
                   fmt::format("SamplePlacements: resting index {} out of range [0, {})", i, poses.size()));
  }
  const scene::Support& s = scene.supports()[static_cast<std::size_t>(support)];
  const std::vector<Vector2d>& area = options.region_W.empty() ? s.polygon_W : options.region_W;
  IMAP_CHECK_ARG(area.size() >= 3, fmt::format("SamplePlacements: support '{}' has a degenerate polygon", s.name));
  Vector2d lo = area[0], hi = area[0];
  for (const Vector2d& p : area) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  PlacementResult result;
  Rng rng(options.seed);
  for (int k = 0; k < options.max_samples && static_cast<int>(result.placements.size()) < options.count; ++k) {
    ++result.samples;
    const int ri = use[static_cast<std::size_t>(k) % use.size()];
    const RestingPose& pose = poses[static_cast<std::size_t>(ri)];
    const double x = rng.Uniform(lo.x(), hi.x());
    const double y = rng.Uniform(lo.y(), hi.y());
    const double yaw = rng.Uniform(-M_PI, M_PI);
    const Isometry3d X_WO = CalcPlacementPose(pose, s, x, y, yaw);
    const PlacementCheck c = CheckPlacement(scene, state, object, support, pose, X_WO, options, data);
    if (c == PlacementCheck::kInCollision) {
      ++result.in_collision;
      continue;
    }
    if (c != PlacementCheck::kValid) {
      ++result.outside;
      continue;
    }
    result.placements.push_back({X_WO, support, ri, x, y, yaw, pose.margin, pose.stability});
  }
  if (result.placements.empty()) {
    result.status = {
        Flag::kNoSolution,
        fmt::format("no stable placement of '{}' on '{}' in {} samples ({} off the surface, {} in collision)",
                    scene.objects()[static_cast<std::size_t>(object)].name, s.name, result.samples, result.outside,
                    result.in_collision)};
  }
  return result;
}

}  // namespace imap::tasks
