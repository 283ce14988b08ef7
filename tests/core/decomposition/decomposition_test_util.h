#pragma once
/// Checks shared by the decomposition tests.

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/decomposition/decomposition.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/validation.h"

namespace imap::decomposition::testing {

/// Every part solid, its recorded volume its mesh's, and each partition's volumes
/// adding up to `volume` within `rel` (relative).
inline void ExpectValidPartition(const DecompositionResult& r, double volume, double rel = 1e-9) {
  std::vector<double> sums(r.num_partitions, 0.0);
  for (std::size_t i = 0; i < r.parts.size(); ++i) {
    const Part& p = r.parts[i];
    const geometry::MeshReport report = geometry::ValidateMesh(p.mesh);
    EXPECT_TRUE(report.IsSolid()) << "part " << i << ": " << geometry::SummarizeMeshReport(report);
    EXPECT_NEAR(p.volume, geometry::CalcSignedVolume(p.mesh), 1e-12 * std::abs(volume)) << "part " << i;
    EXPECT_GT(p.volume, 0.0) << "part " << i;
    EXPECT_GE(p.hull_volume, p.volume * (1.0 - 1e-9)) << "part " << i;
    EXPECT_EQ(p.num_triangles, p.mesh.num_triangles());
    ASSERT_GE(p.node, 0);
    EXPECT_EQ(r.tree[p.node].part, static_cast<int>(i));
    EXPECT_TRUE(r.tree[p.node].children.empty());
    ASSERT_LT(p.partition, r.num_partitions);
    sums[p.partition] += p.volume;
  }
  for (int k = 0; k < r.num_partitions; ++k) {
    EXPECT_NEAR(sums[k], volume, rel * volume) << "partition " << k;
  }
}

}  // namespace imap::decomposition::testing
