#include "core/decomposition/box_tree.h"

namespace imap::decomposition::internal {

int BoxTree::Build(const std::vector<geometry::Aabb>& boxes, const int* ids, int count) {
  if (count <= 0) return -1;
  const int begin = static_cast<int>(items_.size());
  items_.insert(items_.end(), ids, ids + count);
  return BuildRange(boxes, begin, begin + count);
}

int BoxTree::BuildRange(const std::vector<geometry::Aabb>& boxes, int begin, int end) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  geometry::Aabb box, centres;
  for (int i = begin; i < end; ++i) {
    const geometry::Aabb& b = boxes[items_[i]];
    box.Extend(b.min);
    box.Extend(b.max);
    centres.Extend(b.center());
  }
  nodes_[id].box = box;
  if (end - begin <= kLeafSize) {
    nodes_[id].first = begin;
    nodes_[id].count = end - begin;
    return id;
  }
  int axis = 0;
  centres.size().maxCoeff(&axis);
  const int mid = begin + (end - begin) / 2;
  std::nth_element(items_.begin() + begin, items_.begin() + mid, items_.begin() + end, [&](int a, int b) {
    const double ca = boxes[a].min[axis] + boxes[a].max[axis], cb = boxes[b].min[axis] + boxes[b].max[axis];
    return ca < cb || (ca == cb && a < b);
  });
  const int left = BuildRange(boxes, begin, mid);
  const int right = BuildRange(boxes, mid, end);
  nodes_[id].left = left;
  nodes_[id].right = right;
  return id;
}

}  // namespace imap::decomposition::internal
