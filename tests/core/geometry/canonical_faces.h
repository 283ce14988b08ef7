#pragma once
/// @file
/// Test helper: a mesh's faces in a form independent of vertex indexing, for comparing two
/// loaders (or a loader and a writer) face by face.

#include <algorithm>
#include <array>
#include <vector>

#include "core/geometry/mesh.h"

namespace imap::geometry::testing {

/// Triangles as position triples, each rotated to start at its smallest corner (orientation
/// kept), sorted: equal for two meshes with the same faces whatever the indexing.
inline std::vector<std::array<double, 9>> CanonicalFaces(const Mesh& m) {
  std::vector<std::array<double, 9>> out;
  for (int f = 0; f < m.num_triangles(); ++f) {
    std::array<std::array<double, 3>, 3> c;
    for (int k = 0; k < 3; ++k) c[k] = {m.corner(f, k).x(), m.corner(f, k).y(), m.corner(f, k).z()};
    const int first = static_cast<int>(std::min_element(c.begin(), c.end()) - c.begin());
    std::array<double, 9> row;
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 3; ++i) row[3 * k + i] = c[(first + k) % 3][i];
    }
    out.push_back(row);
  }
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace imap::geometry::testing
