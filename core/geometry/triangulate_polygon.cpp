#include "core/geometry/triangulate_polygon.h"

#include <algorithm>
#include <cmath>
#include <limits>

// Ear clipping with hole bridging after Eberly (2002); the bridge search, the
// ear test and the local-inside tests follow mapbox/earcut (ISC licence,
// Agafonkin 2016), rewritten for indices into our own point array and without
// its point filtering, which would leave boundary points out of the caps.

namespace imap::geometry {
namespace {

using Node = PolygonTriangulationScratch::Node;
using Chain = PolygonTriangulationScratch::Chain;

/// Sine of the angle below which a boundary point counts as collinear with its neighbours.
constexpr double kFlatSine = 1e-10;
/// Least sine of an ear's corner angle (no near-zero-area ears), dropped if nothing else is left.
constexpr double kEarSine = 1e-12;

/// Twice the signed area of (a, b, c): > 0 when counter-clockwise.
double Orient(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

/// p inside or on the boundary of the counter-clockwise triangle (a, b, c).
bool InTriangle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                const Eigen::Vector2d& p) {
  return Orient(a, b, p) >= 0.0 && Orient(b, c, p) >= 0.0 && Orient(c, a, p) >= 0.0;
}

class Linked {
 public:
  Linked(const std::vector<Eigen::Vector2d>& points, std::vector<Node>& nodes)
      : points_(points), nodes_(nodes) {}

  const Eigen::Vector2d& P(int n) const { return points_[nodes_[n].point]; }
  int prev(int n) const { return nodes_[n].prev; }
  int next(int n) const { return nodes_[n].next; }
  double Orient3(int a, int b, int c) const { return Orient(P(a), P(b), P(c)); }

  int Add(int point, int after) {
    const int n = static_cast<int>(nodes_.size());
    if (after < 0) {
      nodes_.push_back({point, n, n});
    } else {
      const int nx = nodes_[after].next;
      nodes_.push_back({point, after, nx});
      nodes_[after].next = n;
      nodes_[nx].prev = n;
    }
    return n;
  }
  void Remove(int n) {
    nodes_[nodes_[n].prev].next = nodes_[n].next;
    nodes_[nodes_[n].next].prev = nodes_[n].prev;
  }

  /// Whether the diagonal a-b starts into the polygon's interior at a (earcut's locallyInside).
  bool LocallyInside(int a, int b) const {
    if (Orient3(prev(a), a, next(a)) > 0.0) {  // convex corner
      return Orient3(a, b, next(a)) <= 0.0 && Orient3(a, prev(a), b) <= 0.0;
    }
    return Orient3(a, b, prev(a)) > 0.0 || Orient3(a, next(a), b) > 0.0;
  }

  /// Connects a and b by a bridge (both duplicated); returns the copy of b.
  int Split(int a, int b) {
    const int an = next(a), bp = prev(b);
    const int a2 = static_cast<int>(nodes_.size());
    nodes_.push_back({nodes_[a].point, -1, -1});
    const int b2 = a2 + 1;
    nodes_.push_back({nodes_[b].point, -1, -1});
    nodes_[a].next = b;
    nodes_[b].prev = a;
    nodes_[a2].next = an;
    nodes_[an].prev = a2;
    nodes_[b2].next = a2;
    nodes_[a2].prev = b2;
    nodes_[bp].next = b2;
    nodes_[b2].prev = bp;
    return b2;
  }

  /// Outer-polygon node to bridge the hole's leftmost node `hole` to (earcut's
  /// findHoleBridge: a ray to -x, then the visible reflex vertex of least angle).
  int FindBridge(int hole, int outer) const {
    const Eigen::Vector2d h = P(hole);
    double qx = -std::numeric_limits<double>::infinity();
    int m = -1;
    int p = outer;
    do {
      const Eigen::Vector2d& a = P(p);
      const Eigen::Vector2d& b = P(next(p));
      if (h.y() <= a.y() && h.y() >= b.y() && b.y() != a.y()) {
        const double x = a.x() + (h.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
        if (x <= h.x() && x > qx) {
          qx = x;
          m = a.x() < b.x() ? p : next(p);
          if (x == h.x()) return m;  // the hole touches this edge
        }
      }
      p = next(p);
    } while (p != outer);
    if (m < 0) return -1;
    const int stop = m;
    const Eigen::Vector2d mp = P(m);
    double tan_min = std::numeric_limits<double>::infinity();
    p = m;
    do {
      const Eigen::Vector2d& pp = P(p);
      if (h.x() >= pp.x() && pp.x() >= mp.x() && h.x() != pp.x()) {
        const Eigen::Vector2d t0(h.y() < mp.y() ? h.x() : qx, h.y());
        const Eigen::Vector2d t2(h.y() < mp.y() ? qx : h.x(), h.y());
        // Earcut's triangle (t0, m, t2) is clockwise in our convention: test both windings.
        const bool inside = InTriangle(t0, mp, t2, pp) || InTriangle(t2, mp, t0, pp);
        if (inside) {
          const double tan = std::abs(h.y() - pp.y()) / (h.x() - pp.x());
          if (LocallyInside(p, hole) &&
              (tan < tan_min ||
               (tan == tan_min && (pp.x() > P(m).x() || (pp.x() == P(m).x() && SectorContains(m, p)))))) {
            m = p;
            tan_min = tan;
          }
        }
      }
      p = next(p);
    } while (p != stop);
    return m;
  }

  bool SectorContains(int m, int p) const {
    return Orient3(prev(m), m, prev(p)) > 0.0 && Orient3(next(p), m, next(m)) > 0.0;
  }

  /// Marks every corner of the list holding `start` reflex or not; returns their number.
  int MarkReflex(int start) {
    int count = 0;
    int p = start;
    do {
      nodes_[p].reflex = Orient3(prev(p), p, next(p)) <= 0.0;
      count += nodes_[p].reflex;
      p = next(p);
    } while (p != start);
    return count;
  }
  /// Re-marks corner p after a neighbour was clipped; returns the change in the reflex count.
  int Remark(int p) {
    const bool was = nodes_[p].reflex;
    nodes_[p].reflex = Orient3(prev(p), p, next(p)) <= 0.0;
    return static_cast<int>(nodes_[p].reflex) - static_cast<int>(was);
  }

  /// Whether `ear` can be clipped; with no reflex corner left, every convex one can.
  bool IsEar(int ear, int reflex_count, double min_sine) const {
    const int a = prev(ear), c = next(ear);
    const Eigen::Vector2d& pa = P(a);
    const Eigen::Vector2d& pb = P(ear);
    const Eigen::Vector2d& pc = P(c);
    const double orient = Orient(pa, pb, pc);
    if (orient <= 0.0) return false;  // reflex or flat
    if (orient <= min_sine * (pb - pa).norm() * (pc - pb).norm()) return false;  // a sliver
    if (reflex_count == 0) return true;
    const double x0 = std::min({pa.x(), pb.x(), pc.x()}), x1 = std::max({pa.x(), pb.x(), pc.x()});
    const double y0 = std::min({pa.y(), pb.y(), pc.y()}), y1 = std::max({pa.y(), pb.y(), pc.y()});
    for (int p = next(c); p != a; p = next(p)) {
      const Eigen::Vector2d& q = P(p);
      if (q.x() < x0 || q.x() > x1 || q.y() < y0 || q.y() > y1) continue;
      if (q == pa) continue;
      if (nodes_[p].reflex && InTriangle(pa, pb, pc, q)) return false;
    }
    return true;
  }

 private:
  const std::vector<Eigen::Vector2d>& points_;
  std::vector<Node>& nodes_;
};

/// Builds the circular list of `loop` without its collinear points (recorded as
/// chains on the surviving edges). Returns a node of the list, or -1 when fewer
/// than three points are not collinear.
int LinkLoop(const std::vector<Eigen::Vector2d>& points, const std::vector<int>& loop, double tolerance,
             Linked& list, PolygonTriangulationScratch& s) {
  const int n = static_cast<int>(loop.size());
  if (n < 3) return -1;
  auto flat = [&](int i) {
    const Eigen::Vector2d& a = points[loop[(i + n - 1) % n]];
    const Eigen::Vector2d& b = points[loop[i]];
    const Eigen::Vector2d& c = points[loop[(i + 1) % n]];
    const Eigen::Vector2d u = b - a, v = c - b;
    // |u x (u + v)| / |u + v| is b's distance from the line a-c.
    const double cross = std::abs(u.x() * v.y() - u.y() * v.x());
    return u.dot(v) > 0.0 &&
           (cross <= kFlatSine * u.norm() * v.norm() || cross <= tolerance * (u + v).norm());
  };
  int first_kept = -1;
  for (int i = 0; i < n && first_kept < 0; ++i) {
    if (!flat(i)) first_kept = i;
  }
  if (first_kept < 0) return -1;
  int head = -1, kept = 0;
  int from = loop[first_kept];
  int chain_begin = static_cast<int>(s.chain_points.size());
  for (int k = 1; k <= n; ++k) {
    const int i = (first_kept + k) % n;
    if (k < n && flat(i)) {
      s.chain_points.push_back(loop[i]);
      continue;
    }
    const int count = static_cast<int>(s.chain_points.size()) - chain_begin;
    if (count > 0) s.chains.push_back({from, loop[i], chain_begin, count});
    head = list.Add(from, head);
    ++kept;
    from = loop[i];
    chain_begin = static_cast<int>(s.chain_points.size());
  }
  if (kept < 3) return -1;
  return list.next(head);
}

/// Puts the collinear points back: a triangle with a chained boundary edge
/// becomes a fan from its opposite corner.
void ReinsertChains(PolygonTriangulationScratch& s, std::size_t first, std::vector<Eigen::Vector3i>& out) {
  if (s.chains.empty()) {
    out.insert(out.end(), s.work.begin() + static_cast<std::ptrdiff_t>(first), s.work.end());
    return;
  }
  std::sort(s.chains.begin(), s.chains.end(),
            [](const Chain& a, const Chain& b) { return a.from != b.from ? a.from < b.from : a.to < b.to; });
  auto find = [&](int from, int to) -> const Chain* {
    auto it = std::lower_bound(s.chains.begin(), s.chains.end(), from,
                               [](const Chain& c, int f) { return c.from < f; });
    for (; it != s.chains.end() && it->from == from; ++it) {
      if (it->to == to) return &*it;
    }
    return nullptr;
  };
  for (std::size_t t = first; t < s.work.size(); ++t) {
    const Eigen::Vector3i tri = s.work[t];
    const Chain* chain = nullptr;
    int e = 0;
    for (; e < 3 && chain == nullptr; ++e) chain = find(tri[e], tri[(e + 1) % 3]);
    if (chain == nullptr) {
      out.push_back(tri);
      continue;
    }
    --e;
    const int x = tri[e], y = tri[(e + 1) % 3], z = tri[(e + 2) % 3];
    int a = x;
    for (int k = 0; k < chain->count; ++k) {
      const int c = s.chain_points[chain->begin + k];
      s.work.push_back({a, c, z});  // may hold further chained edges: processed later
      a = c;
    }
    s.work.push_back({a, y, z});
  }
}

}  // namespace

bool TriangulatePolygon(const std::vector<Eigen::Vector2d>& points,
                        const std::vector<std::vector<int>>& loops,
                        std::vector<Eigen::Vector3i>& triangles,
                        PolygonTriangulationScratch& scratch, double collinear_tolerance) {
  PolygonTriangulationScratch& s = scratch;
  s.nodes.clear();
  s.loop_start.clear();
  s.hole_order.clear();
  s.chains.clear();
  s.chain_points.clear();
  s.work.clear();
  if (loops.empty()) return true;
  Linked list(points, s.nodes);
  bool complete = true;
  const int outer = LinkLoop(points, loops[0], collinear_tolerance, list, s);
  if (outer < 0) return false;
  // Holes in order of their leftmost point, each bridged to the polygon so far.
  for (std::size_t h = 1; h < loops.size(); ++h) {
    int start = LinkLoop(points, loops[h], collinear_tolerance, list, s);
    if (start < 0) {
      complete = false;
      continue;
    }
    int left = start;
    for (int p = list.next(start); p != start; p = list.next(p)) {
      const Eigen::Vector2d& q = list.P(p);
      const Eigen::Vector2d& l = list.P(left);
      if (q.x() < l.x() || (q.x() == l.x() && q.y() < l.y())) left = p;
    }
    s.loop_start.push_back(left);
  }
  s.hole_order.resize(s.loop_start.size());
  for (std::size_t i = 0; i < s.hole_order.size(); ++i) s.hole_order[i] = static_cast<int>(i);
  std::sort(s.hole_order.begin(), s.hole_order.end(), [&](int a, int b) {
    const Eigen::Vector2d& pa = list.P(s.loop_start[a]);
    const Eigen::Vector2d& pb = list.P(s.loop_start[b]);
    return pa.x() != pb.x() ? pa.x() < pb.x() : pa.y() < pb.y();
  });
  int ear = outer;
  for (const int h : s.hole_order) {
    const int hole = s.loop_start[h];
    const int bridge = list.FindBridge(hole, ear);
    if (bridge < 0) {
      complete = false;
      continue;
    }
    list.Split(bridge, hole);
    ear = bridge;
  }
  // Ear clipping (earcut's earcutLinked without the z-order index). Clipping
  // only shrinks the neighbours' angles, so the reflex count never grows.
  int reflex_count = list.MarkReflex(ear);
  double min_sine = kEarSine;
  int stop = ear;
  while (list.prev(ear) != list.next(ear)) {
    const int prev = list.prev(ear), next = list.next(ear);
    if (list.IsEar(ear, reflex_count, min_sine)) {
      s.work.push_back({s.nodes[prev].point, s.nodes[ear].point, s.nodes[next].point});
      list.Remove(ear);
      reflex_count += list.Remark(prev) + list.Remark(next);
      min_sine = kEarSine;
      ear = list.next(next);
      stop = ear;
      continue;
    }
    ear = next;
    if (ear == stop) {
      if (min_sine > 0.0) {  // only slivers left: accept them rather than fail
        min_sine = 0.0;
        continue;
      }
      // No ear left: drop a repeated point (a bridge onto itself) and retry once
      // round; else the rest is degenerate or self-intersecting.
      bool removed = false;
      int p = ear;
      do {
        const int q = list.next(p);
        if (s.nodes[q].point == s.nodes[p].point && q != p) {
          list.Remove(q);
          removed = true;
          break;
        }
        p = q;
      } while (p != ear);
      if (!removed) {
        // Three collinear points left: a zero-area remainder, nothing to cap.
        if (list.next(list.next(list.next(ear))) == ear && list.Orient3(list.prev(ear), ear, list.next(ear)) == 0.0) {
          break;
        }
        complete = false;
        break;
      }
      stop = ear = p;
      reflex_count = list.MarkReflex(ear);
    }
  }
  ReinsertChains(s, 0, triangles);
  return complete;
}

}  // namespace imap::geometry
