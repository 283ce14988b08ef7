#include "core/grasp/stability.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "core/common/check.h"

namespace imap::grasp {

Incircle CalcIncircle(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const double la = (b - c).norm(), lb = (c - a).norm(), lc = (a - b).norm();
  const double s = 0.5 * (la + lb + lc);
  // Heron, eq. 3.17; clamp tiny negative products from rounding on slivers.
  const double area = std::sqrt(std::max(0.0, s * (s - la) * (s - lb) * (s - lc)));
  IMAP_CHECK_ARG(area > 1e-14 * std::max(1.0, s * s),
                 fmt::format("triangle must have non-zero area, got area {} with edges {}, {}, {}", area, la, lb, lc));
  Incircle out;
  out.radius = area / s;
  out.center = (la * a + lb * b + lc * c) / (la + lb + lc);
  return out;
}

int CalcStabilityRegion(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                        const Eigen::Vector3d& point, double region_radius) {
  IMAP_CHECK_ARG(std::isfinite(region_radius) && region_radius > 0.0,
                 fmt::format("region_radius must be > 0, got {}", region_radius));
  const Incircle ic = CalcIncircle(a, b, c);
  const double d = (point - ic.center).norm();
  if (d <= 0.5 * region_radius) return 1;
  if (d <= region_radius) return 2;
  return 3;
}

double CalcStabilityPenalty(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                            const Eigen::Vector3d& point, double region_radius, const StabilityWeights& weights) {
  switch (CalcStabilityRegion(a, b, c, point, region_radius)) {
    case 1:
      return weights.inner;
    case 2:
      return weights.middle;
    default:
      return weights.outer;
  }
}

}  // namespace imap::grasp
