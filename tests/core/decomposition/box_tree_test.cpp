#include "core/decomposition/box_tree.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace imap::decomposition::internal {
namespace {

/// Random axis-aligned boxes (sizes up to `size`) in the unit cube, fixed seed.
std::vector<geometry::Aabb> RandomBoxes(int n, double size, unsigned seed) {
  std::mt19937 gen(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<geometry::Aabb> boxes(n);
  for (auto& b : boxes) {
    const Eigen::Vector3d lo(u(gen), u(gen), u(gen));
    b.Extend(lo);
    b.Extend(lo + size * Eigen::Vector3d(u(gen), u(gen), u(gen)));
  }
  return boxes;
}

TEST(BoxTreeTest, NearestIsTheMinimumOverAllItems) {
  const std::vector<geometry::Aabb> boxes = RandomBoxes(500, 0.05, 1);
  // Item "distance": to the box centre, so it is >= the box distance the tree prunes with.
  std::vector<int> ids;
  for (int i = 0; i < 500; i += 2) ids.push_back(i);  // a subset, as one pocket's bridges
  BoxTree tree;
  tree.Build(boxes, ids.data(), 3);  // a first small tree sharing the buffers
  const int root = tree.Build(boxes, ids.data(), static_cast<int>(ids.size()));
  ASSERT_GE(root, 0);
  EXPECT_EQ(tree.Build(boxes, ids.data(), 0), -1);
  std::mt19937 gen(2);
  std::uniform_real_distribution<double> u(-0.2, 1.2);
  for (int q = 0; q < 200; ++q) {
    const Eigen::Vector3d p(u(gen), u(gen), u(gen));
    double brute = std::numeric_limits<double>::infinity();
    for (const int i : ids) brute = std::min(brute, (boxes[i].center() - p).norm());
    int calls = 0;
    const double got = tree.Nearest(root, p, std::numeric_limits<double>::infinity(), 0.0, [&](int i, double best) {
      ++calls;
      EXPECT_EQ(i % 2, 0) << "item outside the tree";
      return std::min(best, (boxes[i].center() - p).norm());
    });
    EXPECT_EQ(got, brute);
    EXPECT_LT(calls, static_cast<int>(ids.size()));  // it prunes
  }
  EXPECT_EQ(tree.Nearest(-1, Eigen::Vector3d::Zero(), 7.0, 0.0, [](int, double b) { return b; }), 7.0);
}

}  // namespace
}  // namespace imap::decomposition::internal
