#include "core/grasp/wrench_space.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "core/common/check.h"

namespace imap::grasp {

int NumPrimitiveWrenches(int num_contacts, const WrenchSpaceParams& params) {
  return params.friction > 0.0 ? num_contacts * params.num_edges : num_contacts;
}

void CheckWrenchSpaceParams(const WrenchSpaceParams& params) {
  IMAP_CHECK_ARG(std::isfinite(params.friction) && params.friction >= 0.0,
                 fmt::format("friction must be finite and >= 0, got {}", params.friction));
  IMAP_CHECK_ARG(params.num_edges >= 3 && params.num_edges <= kMaxConeEdges,
                 fmt::format("num_edges must be in [3, {}], got {}", kMaxConeEdges, params.num_edges));
  IMAP_CHECK_ARG(std::isfinite(params.torque_radius) && params.torque_radius > 0.0,
                 fmt::format("torque_radius must be finite and > 0, got {}", params.torque_radius));
  IMAP_CHECK_ARG(params.center_of_mass.allFinite(), "center_of_mass must be finite");
}

const ConeEdgeAngles& GetConeEdgeAngles(int m) {
  IMAP_CHECK_ARG(m >= 1 && m <= kMaxConeEdges, fmt::format("cone edges must be in [1, {}], got {}", kMaxConeEdges, m));
  static const std::array<ConeEdgeAngles, kMaxConeEdges + 1> kTable = [] {
    std::array<ConeEdgeAngles, kMaxConeEdges + 1> t{};
    for (int n = 1; n <= kMaxConeEdges; ++n) {
      for (int j = 0; j < n; ++j) {
        const double th = 2.0 * std::numbers::pi * j / n;
        t[static_cast<std::size_t>(n)].cos[j] = std::cos(th);
        t[static_cast<std::size_t>(n)].sin[j] = std::sin(th);
      }
    }
    return t;
  }();
  return kTable[static_cast<std::size_t>(m)];
}

int CalcPrimitiveWrenches(std::span<const Contact> contacts, const WrenchSpaceParams& params,
                          std::span<Wrench> out) {
  CheckWrenchSpaceParams(params);
  const int n = static_cast<int>(contacts.size());
  const int count = NumPrimitiveWrenches(n, params);
  IMAP_CHECK_ARG(static_cast<int>(out.size()) >= count,
                 fmt::format("wrench buffer too small: need {}, got {}", count, out.size()));
  const double lambda = 1.0 / params.torque_radius;
  const int m = params.friction > 0.0 ? params.num_edges : 0;
  const ConeEdgeAngles& angles = GetConeEdgeAngles(std::max(m, 1));
  const double* cs = angles.cos;
  const double* sn = angles.sin;
  int k = 0;
  for (int i = 0; i < n; ++i) {
    const Contact& c = contacts[i];
    IMAP_CHECK_ARG(std::abs(c.normal.squaredNorm() - 1.0) < 1e-9,
                   fmt::format("contacts[{}].normal must be a unit vector, |n| = {}", i, c.normal.norm()));
    const Eigen::Vector3d r = lambda * (c.point - params.center_of_mass);
    if (m == 0) {
      out[k].head<3>() = c.normal;
      out[k].tail<3>() = r.cross(c.normal);
      ++k;
      continue;
    }
    IMAP_CHECK_ARG(std::abs(c.tangent.squaredNorm() - 1.0) < 1e-9 && std::abs(c.tangent.dot(c.normal)) < 1e-9,
                   fmt::format("contacts[{}].tangent must be a unit vector orthogonal to the normal", i));
    const Eigen::Vector3d t1 = params.friction * c.tangent;
    const Eigen::Vector3d t2 = params.friction * c.normal.cross(c.tangent);
    // Torques are linear in f: tau_j = r x n + cos r x t1 + sin r x t2.
    const Eigen::Vector3d tn = r.cross(c.normal), tt1 = r.cross(t1), tt2 = r.cross(t2);
    for (int j = 0; j < m; ++j, ++k) {
      out[k].head<3>() = c.normal + cs[j] * t1 + sn[j] * t2;
      out[k].tail<3>() = tn + cs[j] * tt1 + sn[j] * tt2;
    }
  }
  return count;
}

}  // namespace imap::grasp
