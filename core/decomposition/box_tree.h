#pragma once
/// @file
/// Internal: a bounding-box hierarchy over caller-numbered items (here the bridge
/// facets of a pocket), for the query the concavity analysis repeats per notch: the
/// nearest item to a point, with the caller's exact distance at the leaves. Several
/// trees can share one BoxTree (one per pocket); each Build returns its root.
///
/// Median split on the longest axis of the item centres (ties by item id), so the
/// tree is a function of its input alone: deterministic. Build O(n log n); a query
/// visits O(log n + k) nodes for k items near the query. No allocation in queries.

#include <algorithm>
#include <array>
#include <vector>

#include <Eigen/Core>

#include "core/geometry/mesh.h"

namespace imap::decomposition::internal {

/// Bounding-box hierarchy over items with given boxes.
class BoxTree {
 public:
  /// A node: its box and either two children or a range of items.
  struct Node {
    geometry::Aabb box;
    int left = -1, right = -1;  ///< children, -1 for a leaf
    int first = 0, count = 0;   ///< leaf items: items()[first, first + count)
  };

  /// Forgets every tree (keeps the buffers).
  void Clear() {
    nodes_.clear();
    items_.clear();
  }

  /// Adds a tree over items `ids[0, count)` whose boxes are `boxes[id]` (non-empty)
  /// and returns its root, or -1 when count == 0.
  int Build(const std::vector<geometry::Aabb>& boxes, const int* ids, int count);

  /// Nearest item to `p` in the tree at `root`: `distance(id, best)` returns
  /// min(best, distance from p to item id) [m]; subtrees whose box is farther than
  /// best + margin are skipped (margin >= 0 absorbs rounding, so the result is the
  /// minimum over all items). Returns the smallest distance found, at most `best`.
  template <typename Distance>
  double Nearest(int root, const Eigen::Vector3d& p, double best, double margin, Distance&& distance) const {
    if (root < 0) return best;
    std::array<int, kMaxDepth> stack;
    int top = 0;
    stack[top++] = root;
    while (top > 0) {
      const Node& node = nodes_[stack[--top]];
      if (BoxDistance(node.box, p) > best + margin) continue;
      if (node.left < 0) {
        for (int i = node.first; i < node.first + node.count; ++i) best = distance(items_[i], best);
        continue;
      }
      // Nearer child last, so it is popped first.
      const double dl = BoxDistance(nodes_[node.left].box, p), dr = BoxDistance(nodes_[node.right].box, p);
      stack[top++] = dl <= dr ? node.right : node.left;
      stack[top++] = dl <= dr ? node.left : node.right;
    }
    return best;
  }

  /// Euclidean distance from p to the box (0 inside) [m].
  static double BoxDistance(const geometry::Aabb& box, const Eigen::Vector3d& p) {
    return (p - p.cwiseMax(box.min).cwiseMin(box.max)).norm();
  }

  const std::vector<Node>& nodes() const { return nodes_; }
  const std::vector<int>& items() const { return items_; }

 private:
  static constexpr int kLeafSize = 4;
  /// Stack bound: median splits give depth <= log2(n) + 1, far below this for any int n.
  static constexpr int kMaxDepth = 2 * 64;

  int BuildRange(const std::vector<geometry::Aabb>& boxes, int begin, int end);

  std::vector<Node> nodes_;
  std::vector<int> items_;
};

}  // namespace imap::decomposition::internal
