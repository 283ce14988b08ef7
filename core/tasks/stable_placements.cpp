#include "core/tasks/stable_placements.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>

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

}  // namespace

Isometry3d RestingPose::X_SO() const {
  Isometry3d X = Isometry3d::Identity();
  X.linear() = R_SO;
  X.translation() = Vector3d(0.0, 0.0, z_SO);
  return X;
}

std::vector<RestingPose> CalcRestingPoses(const geometry::Mesh& mesh_O, const Vector3d& p_OC_O,
                                          const RestingPoseOptions& options) {
  IMAP_CHECK_ARG(options.min_margin >= 0.0,
                 fmt::format("CalcRestingPoses: min_margin must be >= 0, got {}", options.min_margin));
  IMAP_CHECK_ARG(options.coplanar_tolerance >= 0.0,
                 fmt::format("CalcRestingPoses: coplanar_tolerance must be >= 0, got {}", options.coplanar_tolerance));
  IMAP_CHECK_ARG(p_OC_O.allFinite(), "CalcRestingPoses: centre of mass is not finite");
  const geometry::ConvexHull hull = geometry::CalcConvexHull(mesh_O);
  const std::size_t nf = hull.planes.size();

  // Merge near-coplanar planar facets (Qhull merges within its own tolerance already).
  std::vector<int> group(nf, -1);
  std::vector<std::vector<int>> groups;
  for (std::size_t f = 0; f < nf; ++f) {
    if (group[f] >= 0) continue;
    group[f] = static_cast<int>(groups.size());
    groups.push_back({static_cast<int>(f)});
    for (std::size_t g = f + 1; g < nf; ++g) {
      if (group[g] >= 0) continue;
      if ((hull.planes[f].head<3>() - hull.planes[g].head<3>()).norm() < options.coplanar_tolerance &&
          std::abs(hull.planes[f].w() - hull.planes[g].w()) < options.coplanar_tolerance) {
        group[g] = group[f];
        groups.back().push_back(static_cast<int>(g));
      }
    }
  }
  std::vector<std::vector<int>> group_vertices(groups.size());
  for (std::size_t t = 0; t < hull.mesh.triangles.size(); ++t) {
    const int gi = group[static_cast<std::size_t>(hull.facet_of_triangle[t])];
    for (int k = 0; k < 3; ++k) group_vertices[static_cast<std::size_t>(gi)].push_back(hull.mesh.triangles[t][k]);
  }

  std::vector<RestingPose> poses;
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    Vector3d n = Vector3d::Zero();
    for (int f : groups[gi]) n += hull.planes[static_cast<std::size_t>(f)].head<3>();
    n.normalize();
    RestingPose pose;
    pose.n_O = n;
    pose.R_SO = Eigen::Quaterniond::FromTwoVectors(n, -Vector3d::UnitZ()).toRotationMatrix();
    // Lowest point of the whole mesh (not only the hull) defines the height, so the posed mesh
    // touches the surface exactly.
    double min_z = std::numeric_limits<double>::infinity();
    for (const Vector3d& v : mesh_O.vertices) min_z = std::min(min_z, (pose.R_SO * v).z());
    pose.z_SO = -min_z;
    std::vector<Vector2d> pts;
    for (int vi : group_vertices[gi])
      pts.push_back((pose.R_SO * hull.mesh.vertices[static_cast<std::size_t>(vi)]).head<2>());
    pose.polygon_S = ConvexHull2d(std::move(pts));
    const Vector3d c_S = pose.R_SO * p_OC_O;
    pose.p_SC_xy = c_S.head<2>();
    pose.com_height = c_S.z() + pose.z_SO;
    pose.margin = InsideMargin(pose.polygon_S, pose.p_SC_xy);
    if (pose.margin >= options.min_margin) poses.push_back(std::move(pose));
  }
  std::stable_sort(poses.begin(), poses.end(), [](const RestingPose& a, const RestingPose& b) {
    if (a.margin != b.margin) return a.margin > b.margin;
    return a.com_height < b.com_height;
  });
  return poses;
}

std::vector<RestingPose> CalcRestingPoses(const geometry::Mesh& mesh_O, const RestingPoseOptions& options) {
  const geometry::MassProperties mp = geometry::CalcMassProperties(mesh_O, 1.0);
  return CalcRestingPoses(mesh_O, mp.center_of_mass, options);
}

int FindRestingPose(const std::vector<RestingPose>& poses, const Eigen::Isometry3d& X_WO) {
  const Eigen::Vector3d down_O = X_WO.linear().transpose() * -Eigen::Vector3d::UnitZ();
  for (std::size_t i = 0; i < poses.size(); ++i)
    if ((poses[i].n_O - down_O).norm() < 1e-3) return static_cast<int>(i);
  return -1;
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
    result.placements.push_back({X_WO, support, ri, x, y, yaw, pose.margin});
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
