#include "core/grasp/grasp_frames.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <tuple>

#include "core/common/check.h"

namespace imap::grasp {

using Eigen::AngleAxisd;
using Eigen::Isometry3d;
using Eigen::Matrix3d;
using Eigen::Vector3d;

std::vector<GraspFrame> GenerateGraspFrames(const geometry::Mesh& mesh,
                                            const geometry::MassProperties& mass,
                                            const GraspFrameOptions& options, const StopToken& stop) {
  IMAP_CHECK_ARG(options.tilt_steps >= 0,
                 fmt::format("tilt_steps must be >= 0, got {}", options.tilt_steps));
  IMAP_CHECK_ARG(options.roll_steps >= 1,
                 fmt::format("roll_steps must be >= 1, got {}", options.roll_steps));
  IMAP_CHECK_ARG(options.displacement_steps >= 0,
                 fmt::format("displacement_steps must be >= 0, got {}", options.displacement_steps));
  IMAP_CHECK_ARG(std::isfinite(options.tilt_angle),
                 fmt::format("tilt_angle must be finite, got {}", options.tilt_angle));
  IMAP_CHECK_ARG(!mesh.vertices.empty(), "mesh has no vertices");

  const Vector3d& p_OC = mass.center_of_mass;
  const Matrix3d& R_OP = mass.principal_axes;

  // Extent of the object along each principal axis, relative to the COM.
  Vector3d lo = Vector3d::Constant(std::numeric_limits<double>::infinity());
  Vector3d hi = -lo;
  for (const Vector3d& v : mesh.vertices) {
    const Vector3d p_P = R_OP.transpose() * (v - p_OC);
    lo = lo.cwiseMin(p_P);
    hi = hi.cwiseMax(p_P);
  }

  std::vector<GraspFrame> frames;
  const int n_tilt = 2 * options.tilt_steps + 1;
  frames.reserve(static_cast<std::size_t>(6 * n_tilt * n_tilt * options.roll_steps *
                                          (options.displacement_steps + 1)));
  for (int axis = 0; axis < 3; ++axis) {
    for (int sign : {1, -1}) {
      // Base frame: Z along the signed axis, X and Y the other two principal
      // axes, right-handed.
      const Vector3d z = sign * R_OP.col(axis);
      const Vector3d x = R_OP.col((axis + 1) % 3);
      const Vector3d y = z.cross(x);
      Matrix3d R_OB;
      R_OB << x, y, z;

      // The object's extent along the signed approach axis.
      const double a_lo = sign > 0 ? lo[axis] : -hi[axis];
      const double a_hi = sign > 0 ? hi[axis] : -lo[axis];
      const double step = (a_hi - a_lo) / (options.displacement_steps + 1);
      std::vector<double> displacements;
      displacements.push_back(0.0);
      for (int k = 1; k <= options.displacement_steps + 1; ++k) {
        const double d = a_lo + k * step;
        if (d > a_lo && d < a_hi && std::abs(d) > 1e-12 * (a_hi - a_lo)) displacements.push_back(d);
      }
      // Division points only cover the object; the COM itself comes first.
      if (options.displacement_steps == 0) displacements.resize(1);

      for (double d : displacements) {
        if (stop.stop_requested()) return {};
        for (int tx = -options.tilt_steps; tx <= options.tilt_steps; ++tx) {
          for (int ty = -options.tilt_steps; ty <= options.tilt_steps; ++ty) {
            for (int r = 0; r < options.roll_steps; ++r) {
              GraspFrame f;
              f.axis = axis;
              f.sign = sign;
              f.displacement = d;
              f.tilt_x = tx * options.tilt_angle;
              f.tilt_y = ty * options.tilt_angle;
              f.roll = r * std::numbers::pi / options.roll_steps;
              const Matrix3d R_BG = (AngleAxisd(f.roll, Vector3d::UnitZ()) *
                                     AngleAxisd(f.tilt_x, Vector3d::UnitX()) *
                                     AngleAxisd(f.tilt_y, Vector3d::UnitY()))
                                        .toRotationMatrix();
              f.X_OG.linear() = R_OB * R_BG;
              f.X_OG.translation() = p_OC + d * z;
              frames.push_back(f);
            }
          }
        }
      }
    }
  }

  // Nearest the COM first; ties broken by tilt, roll, axis, sign (stable and
  // independent of the generation order above).
  auto key = [](const GraspFrame& f) {
    return std::make_tuple(std::abs(f.displacement), std::abs(f.tilt_x) + std::abs(f.tilt_y),
                           f.roll, f.axis, -f.sign, f.displacement, f.tilt_x, f.tilt_y);
  };
  if (stop.stop_requested()) return {};
  std::stable_sort(frames.begin(), frames.end(),
                   [&](const GraspFrame& a, const GraspFrame& b) { return key(a) < key(b); });
  return frames;
}

}  // namespace imap::grasp
