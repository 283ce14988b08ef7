#include "core/geometry/mesh_collider.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/common/check.h"
#include "core/geometry/raycast.h"

namespace imap::geometry {

using Eigen::Vector3d;

namespace {

constexpr int kLeafSize = 4;
/// Deep enough for any tree built here: a median split halves the triangles per level.
constexpr int kMaxDepth = 64;

/// Squared distance from p to box (0 inside).
double PointBoxDistanceSquared(const Vector3d& p, const Eigen::AlignedBox3d& box) {
  const Vector3d d = (box.min() - p).cwiseMax(p - box.max()).cwiseMax(0.0);
  return d.squaredNorm();
}

/// Rounding allowance [m] of a plane distance n . x - offset: relative 1e-12 of the magnitudes
/// involved, so that a plane rejection is only ever taken where the exact test would reject.
template <typename T>
double PlaneSlack(const T& t, const Vector3d& x) {
  return 1e-12 * (std::abs(t.offset) + x.cwiseAbs().sum() + t.a.cwiseAbs().sum() + 1.0);
}

bool BoxesOverlap(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  return (a.min().array() <= b.max().array()).all() && (b.min().array() <= a.max().array()).all();
}

}  // namespace

MeshCollider::MeshCollider(const Mesh& mesh) {
  IMAP_CHECK_ARG(!mesh.empty(), "mesh collider: the mesh has no triangles");
  const int nv = mesh.num_vertices();
  const int nt = mesh.num_triangles();
  std::vector<Tri> tris(static_cast<std::size_t>(nt));
  std::vector<Vector3d> centroid(static_cast<std::size_t>(nt));
  for (int f = 0; f < nt; ++f) {
    const Mesh::Triangle& t = mesh.triangles[static_cast<std::size_t>(f)];
    IMAP_CHECK_ARG(t.minCoeff() >= 0 && t.maxCoeff() < nv, "mesh collider: triangle index out of range");
    const Vector3d &a = mesh.corner(f, 0), &b = mesh.corner(f, 1), &c = mesh.corner(f, 2);
    const Vector3d cross = (b - a).cross(c - a);
    const double len = cross.norm();
    const Vector3d n = len > 0.0 ? Vector3d(cross / len) : Vector3d::Zero();
    tris[static_cast<std::size_t>(f)] = {a, b, c, n, n.dot(a)};
    centroid[static_cast<std::size_t>(f)] = mesh.FaceCentroid(f);
  }
  std::vector<int> order(static_cast<std::size_t>(nt));
  std::iota(order.begin(), order.end(), 0);
  nodes_.reserve(static_cast<std::size_t>(2 * (nt / kLeafSize + 1)));
  // Top-down: split at the median centroid along the widest axis of the centroids (ties
  // broken by index, so the tree is deterministic).
  struct Job {
    int node, begin, end;
  };
  std::vector<Job> jobs;
  nodes_.emplace_back();
  jobs.push_back({0, 0, nt});
  while (!jobs.empty()) {
    const Job job = jobs.back();
    jobs.pop_back();
    Eigen::AlignedBox3d box, cbox;
    for (int i = job.begin; i < job.end; ++i) {
      const Tri& t = tris[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])];
      box.extend(t.a);
      box.extend(t.b);
      box.extend(t.c);
      cbox.extend(centroid[static_cast<std::size_t>(order[static_cast<std::size_t>(i)])]);
    }
    nodes_[static_cast<std::size_t>(job.node)].box = box;
    if (job.end - job.begin <= kLeafSize) {
      nodes_[static_cast<std::size_t>(job.node)].first = job.begin;
      nodes_[static_cast<std::size_t>(job.node)].count = job.end - job.begin;
      continue;
    }
    int axis = 0;
    cbox.diagonal().maxCoeff(&axis);
    const int mid = job.begin + (job.end - job.begin) / 2;
    std::nth_element(order.begin() + job.begin, order.begin() + mid, order.begin() + job.end, [&](int x, int y) {
      const double cx = centroid[static_cast<std::size_t>(x)][axis], cy = centroid[static_cast<std::size_t>(y)][axis];
      return cx < cy || (cx == cy && x < y);
    });
    const int child = static_cast<int>(nodes_.size());
    nodes_[static_cast<std::size_t>(job.node)].first = child;
    nodes_[static_cast<std::size_t>(job.node)].count = 0;
    nodes_.emplace_back();
    nodes_.emplace_back();
    jobs.push_back({child + 1, mid, job.end});
    jobs.push_back({child, job.begin, mid});
  }
  tris_.reserve(static_cast<std::size_t>(nt));
  for (int f : order) tris_.push_back(tris[static_cast<std::size_t>(f)]);
}

template <typename NodeTest, typename LeafTest>
bool MeshCollider::Traverse(NodeTest&& node_test, LeafTest&& leaf_test) const {
  int stack[kMaxDepth * 2];
  int top = 0;
  stack[top++] = 0;
  while (top > 0) {
    const Node& n = nodes_[static_cast<std::size_t>(stack[--top])];
    if (!node_test(n.box)) continue;
    if (n.count > 0) {
      for (int i = n.first; i < n.first + n.count; ++i) {
        if (leaf_test(tris_[static_cast<std::size_t>(i)])) return true;
      }
    } else {
      IMAP_DEMAND(top + 2 <= kMaxDepth * 2);
      stack[top++] = n.first + 1;
      stack[top++] = n.first;
    }
  }
  return false;
}

bool MeshCollider::HitsSphere(const Vector3d& c, double r) const {
  const double r2 = r * r;
  // Leaf: the plane first (a point at distance >= r from the plane is >= r from the triangle;
  // the plane distance is computed with a relative margin so rounding never rejects a hit).
  return Traverse([&](const Eigen::AlignedBox3d& box) { return PointBoxDistanceSquared(c, box) < r2; },
                  [&](const Tri& t) {
                    if (std::abs(t.n.dot(c) - t.offset) >= r + PlaneSlack(t, c)) return false;
                    return (ClosestPointOnTriangle(c, t.a, t.b, t.c) - c).squaredNorm() < r2;
                  });
}

bool MeshCollider::HitsCapsule(const Vector3d& a, const Vector3d& b, double r) const {
  const double r2 = r * r;
  Eigen::AlignedBox3d cap(a.cwiseMin(b), a.cwiseMax(b));
  cap.min().array() -= r;
  cap.max().array() += r;
  return Traverse([&](const Eigen::AlignedBox3d& box) { return BoxesOverlap(box, cap); },
                  [&](const Tri& t) {
                    // Both ends >= r on the same side of the plane: the segment is too.
                    const double da = t.n.dot(a) - t.offset, db = t.n.dot(b) - t.offset;
                    const double slack = PlaneSlack(t, a) + PlaneSlack(t, b);
                    if ((da >= r + slack && db >= r + slack) || (da <= -r - slack && db <= -r - slack)) return false;
                    return SegmentTriangleDistanceSquared(a, b, t.a, t.b, t.c) < r2;
                  });
}

bool MeshCollider::HitsBox(const Eigen::Isometry3d& X_MB, const Vector3d& half) const {
  const Eigen::Matrix3d& R = X_MB.linear();
  const Vector3d& p = X_MB.translation();
  const Eigen::Matrix3d R_abs = R.cwiseAbs();
  const Vector3d e_M = R_abs * half;  // half extents of the box's bounds in M
  const Eigen::AlignedBox3d bounds(p - e_M, p + e_M);
  const Eigen::Matrix3d R_T = R.transpose();
  const Eigen::Matrix3d R_T_abs = R_abs.transpose();
  return Traverse(
      [&](const Eigen::AlignedBox3d& box) {
        if (!BoxesOverlap(box, bounds)) return false;
        // The box's own face axes: the node box projected on them.
        const Vector3d d = R_T * (box.center() - p);
        const Vector3d e = R_T_abs * (0.5 * box.diagonal());
        return (d.cwiseAbs().array() <= (e + half).array()).all();
      },
      [&](const Tri& t) {
        // The triangle's plane against the box first (its radius along n is |R^T n| . half).
        if (std::abs(t.n.dot(p) - t.offset) > (R_T * t.n).cwiseAbs().dot(half) + PlaneSlack(t, p)) return false;
        return TriangleOverlapsCenteredBox(R_T * (t.a - p), R_T * (t.b - p), R_T * (t.c - p), half);
      });
}

double SegmentSegmentDistanceSquared(const Vector3d& p1, const Vector3d& q1, const Vector3d& p2,
                                     const Vector3d& q2) {
  // Ericson 5.1.9 (ClosestPtSegmentSegment).
  const Vector3d d1 = q1 - p1, d2 = q2 - p2, r = p1 - p2;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kTiny = 1e-300;
  double s = 0.0, t = 0.0;
  if (a <= kTiny && e <= kTiny) return r.squaredNorm();
  if (a <= kTiny) {
    t = std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kTiny) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2);
      const double denom = a * e - b * b;
      s = denom > 0.0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0.0) {
        t = 0.0;
        s = std::clamp(-c / a, 0.0, 1.0);
      } else if (t > 1.0) {
        t = 1.0;
        s = std::clamp((b - c) / a, 0.0, 1.0);
      }
    }
  }
  return (p1 + s * d1 - (p2 + t * d2)).squaredNorm();
}

double SegmentTriangleDistanceSquared(const Vector3d& p, const Vector3d& q, const Vector3d& a, const Vector3d& b,
                                      const Vector3d& c) {
  // Crossing: the segment meets the triangle's plane inside the triangle.
  const Vector3d n = (b - a).cross(c - a);
  const double dp = n.dot(p - a), dq = n.dot(q - a);
  if ((dp <= 0.0 && dq >= 0.0) || (dp >= 0.0 && dq <= 0.0)) {
    if (dp != dq) {
      const Vector3d x = p + (dp / (dp - dq)) * (q - p);
      // Inside when x is on the inner side of all three edges (n-oriented).
      const bool inside = n.dot((b - a).cross(x - a)) >= 0.0 && n.dot((c - b).cross(x - b)) >= 0.0 &&
                          n.dot((a - c).cross(x - c)) >= 0.0;
      if (inside && n.squaredNorm() > 0.0) return 0.0;
    }
  }
  // Otherwise the closest pair has an end of the segment or a point of a triangle edge.
  double best = (ClosestPointOnTriangle(p, a, b, c) - p).squaredNorm();
  best = std::min(best, (ClosestPointOnTriangle(q, a, b, c) - q).squaredNorm());
  best = std::min(best, SegmentSegmentDistanceSquared(p, q, a, b));
  best = std::min(best, SegmentSegmentDistanceSquared(p, q, b, c));
  best = std::min(best, SegmentSegmentDistanceSquared(p, q, c, a));
  return best;
}

bool TriangleOverlapsCenteredBox(const Vector3d& v0, const Vector3d& v1, const Vector3d& v2, const Vector3d& h) {
  // Akenine-Möller, "Fast 3D triangle-box overlap testing" (2001), in the box's frame.
  // 1. The box's face normals: the triangle's bounds against the box.
  for (int i = 0; i < 3; ++i) {
    const double lo = std::min({v0[i], v1[i], v2[i]}), hi = std::max({v0[i], v1[i], v2[i]});
    if (lo > h[i] || hi < -h[i]) return false;
  }
  const Vector3d e0 = v1 - v0, e1 = v2 - v1, e2 = v0 - v2;
  // 2. The nine cross products of the box axes with the triangle's edges.
  const Vector3d* edges[3] = {&e0, &e1, &e2};
  const Vector3d* verts[3] = {&v0, &v1, &v2};
  for (const Vector3d* e : edges) {
    for (int i = 0; i < 3; ++i) {
      // axis = unit_i x e
      Vector3d axis = Vector3d::Zero();
      const int j = (i + 1) % 3, k = (i + 2) % 3;
      axis[j] = -(*e)[k];
      axis[k] = (*e)[j];
      double lo = axis.dot(*verts[0]), hi = lo;
      for (int v = 1; v < 3; ++v) {
        const double x = axis.dot(*verts[v]);
        lo = std::min(lo, x);
        hi = std::max(hi, x);
      }
      const double rad = h[j] * std::abs(axis[j]) + h[k] * std::abs(axis[k]);
      if (lo > rad || hi < -rad) return false;
    }
  }
  // 3. The triangle's normal: the plane against the box.
  const Vector3d n = e0.cross(e1);
  const double d = n.dot(v0);
  const double rad = h.dot(n.cwiseAbs());
  return std::abs(d) <= rad;
}

}  // namespace imap::geometry
