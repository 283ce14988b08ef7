#include "core/grasp/wrench_hull.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/grasp/qhull_epsilon.h"

namespace imap::grasp {
namespace {

constexpr double kTol = kHullTolerance;
// Smallest pivot accepted when solving for a facet plane; below it the 6 points are
// (numerically) affinely dependent.
constexpr double kPivotTol = 1e-14;

// Unit normal n (oriented away from `interior`) and offset b of the hyperplane through the 6
// points w[v[0..5]], by Gauss-Jordan elimination with complete pivoting of the 5x6 matrix of
// edge vectors. Returns false if the points are affinely dependent.
bool CalcPlane(const Wrench* w, const std::array<int, 6>& v, const Wrench& interior, Wrench& n,
               double& b) {
  double a[5][6];
  const Wrench& w0 = w[v[0]];
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 6; ++j) a[i][j] = w[v[i + 1]][j] - w0[j];
  int col[6] = {0, 1, 2, 3, 4, 5};
  for (int r = 0; r < 5; ++r) {
    int pi = r, pj = r;
    double best = -1.0;
    for (int i = r; i < 5; ++i)
      for (int j = r; j < 6; ++j) {
        const double x = std::abs(a[i][col[j]]);
        if (x > best) best = x, pi = i, pj = j;
      }
    if (best < kPivotTol) return false;
    if (pi != r)
      for (int j = 0; j < 6; ++j) std::swap(a[r][j], a[pi][j]);
    std::swap(col[r], col[pj]);
    const double inv = 1.0 / a[r][col[r]];
    for (int i = 0; i < 5; ++i) {
      if (i == r) continue;
      const double f = a[i][col[r]] * inv;
      if (f == 0.0) continue;
      for (int j = r; j < 6; ++j) a[i][col[j]] -= f * a[r][col[j]];
    }
  }
  n[col[5]] = 1.0;
  for (int r = 0; r < 5; ++r) n[col[r]] = -a[r][col[5]] / a[r][col[r]];
  n.normalize();
  b = n.dot(w0);
  if (n.dot(interior) > b) {
    n = -n;
    b = -b;
  }
  return true;
}

// Largest |n . w - b| accepted over the 6 vertices of a facet whose plane PlaneThroughRidge
// built from its neighbours' normals (relative to the wrenches' size); above it, CalcPlane
// solves the vertices afresh. Far below kTol, far above a plane solved from the vertices.
constexpr double kRidgePlaneResidual = 1e-13;

// The plane of the facet that replaces visible facet F (normal nf) across its ridge shared with
// the hidden facet G (normal ng), with vertices v (F's, one replaced by the apex p): the
// ridge's 4 edge vectors are orthogonal to both nf and ng, so the new normal is their
// combination orthogonal to d = p - r0 (r0 on the ridge), (ng . d) nf - (nf . d) ng: 12
// dot products instead of an elimination. Its residual on the 6 vertices is checked, and
// CalcPlane takes over when it is not tiny (nearly coplanar neighbours).
bool PlaneThroughRidge(const Wrench* w, const std::array<int, 6>& v, int apex_slot, const Wrench& nf,
                       const Wrench& ng, const Wrench& interior, Wrench& n, double& b) {
  const Wrench& r0 = w[v[apex_slot == 0 ? 1 : 0]];
  const Wrench d = w[v[apex_slot]] - r0;
  n = ng.dot(d) * nf - nf.dot(d) * ng;
  const double len = n.norm();
  if (len > 1e-6) {
    n /= len;
    b = n.dot(r0);
    double size = 1.0, residual = 0.0;
    for (int i = 0; i < 6; ++i) {
      const Wrench& x = w[v[i]];
      size = std::max(size, x.cwiseAbs().maxCoeff());
      residual = std::max(residual, std::abs(n.dot(x) - b));
    }
    if (residual <= kRidgePlaneResidual * size) {
      if (n.dot(interior) > b) {
        n = -n;
        b = -b;
      }
      return true;
    }
  }
  return CalcPlane(w, v, interior, n, b);
}

// Greedy full-dimensional simplex: returns false if the points span fewer than 6 dimensions.
bool FindInitialSimplex(std::span<const Wrench> w, std::array<int, 7>& s) {
  const int count = static_cast<int>(w.size());
  if (count < 7) return false;
  // First vertex: the farthest point from the centroid, second: farthest from the first.
  Wrench centroid = Wrench::Zero();
  for (const Wrench& x : w) centroid += x;
  centroid /= count;
  int best = 0;
  double best_d = -1.0;
  for (int i = 0; i < count; ++i) {
    const double d = (w[i] - centroid).squaredNorm();
    if (d > best_d) best_d = d, best = i;
  }
  s[0] = best;
  Wrench basis[6];
  for (int k = 1; k <= 6; ++k) {
    best = -1;
    best_d = -1.0;
    Wrench best_r = Wrench::Zero();
    for (int i = 0; i < count; ++i) {
      Wrench r = w[i] - w[s[0]];
      for (int q = 0; q < k - 1; ++q) r -= basis[q].dot(r) * basis[q];
      const double d = r.squaredNorm();
      if (d > best_d) best_d = d, best = i, best_r = r;
    }
    if (best_d <= kTol * kTol) return false;
    // Re-orthogonalise once for accuracy.
    for (int q = 0; q < k - 1; ++q) best_r -= basis[q].dot(best_r) * basis[q];
    basis[k - 1] = best_r.normalized();
    s[k] = best;
  }
  return true;
}

std::uint64_t PackRidgeKey(const std::array<int, 6>& v, int skip_a, int skip_b) {
  int k[4];
  int c = 0;
  for (int i = 0; i < 6; ++i)
    if (i != skip_a && i != skip_b) k[c++] = v[i];
  std::sort(k, k + 4);
  return (static_cast<std::uint64_t>(k[0]) << 48) | (static_cast<std::uint64_t>(k[1]) << 32) |
         (static_cast<std::uint64_t>(k[2]) << 16) | static_cast<std::uint64_t>(k[3]);
}

HullMargin Fallback(std::span<const Wrench> w) {
  HullMargin out = CalcWrenchHullMarginQhull(w);
  out.used_fallback = true;
  return out;
}

}  // namespace

WrenchHullData::WrenchHullData() {
  facets_.reserve(1024);
  heap_.reserve(1024);
  stack_.reserve(256);
  visible_.reserve(256);
  horizon_.reserve(256);
  new_facets_.reserve(256);
  keys_.reserve(1280);
}

HullMargin CalcWrenchHullMargin(std::span<const Wrench> w, HullMode mode, WrenchHullData& data) {
  HullMargin out;
  const int count = static_cast<int>(w.size());
  if (count >= (1 << 16)) return Fallback(w);  // ridge keys pack 16-bit indices
  std::array<int, 7> simplex;
  if (!FindInitialSimplex(w, simplex)) return out;  // rank < 6: origin on the boundary at best

  if (data.stamp_ > (1u << 31)) {  // stamps must not wrap round to the ones already stored
    data.stamp_ = 0;
    data.ridge_table_.assign(data.ridge_table_.size(), {0u, 0});
  }
  auto& facets = data.facets_;
  auto& heap = data.heap_;
  facets.clear();
  heap.clear();
  Wrench interior = Wrench::Zero();
  for (int i : simplex) interior += w[i];
  interior /= 7.0;

  const auto push_heap = [&](int f) {
    heap.emplace_back(-facets[f].b, f);
    std::push_heap(heap.begin(), heap.end());
  };
  // The 7 facets of the simplex: facet k omits vertex k; its neighbour opposite vertex
  // simplex[l] is facet l.
  for (int k = 0; k < 7; ++k) {
    WrenchHullData::Facet f;
    int c = 0;
    for (int l = 0; l < 7; ++l) {
      if (l == k) continue;
      f.v[c] = simplex[l];
      f.adj[c] = l;
      ++c;
    }
    if (!CalcPlane(w.data(), f.v, interior, f.n, f.b)) return Fallback(w);
    f.stamp = 0;
    f.visible = false;
    f.alive = true;
    facets.push_back(f);
  }
  for (int k = 0; k < 7; ++k) push_heap(k);

  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end());
    const int fi = heap.back().second;
    heap.pop_back();
    if (!facets[fi].alive) continue;
    const Wrench nf = facets[fi].n;
    const double bf = facets[fi].b;
    if (mode == HullMode::kForceClosureOnly && bf > kTol) {
      out.force_closure = true;
      out.epsilon = bf;
      break;
    }
    int apex = -1;
    double h = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < count; ++i) {
      const double d = nf.dot(w[i]);
      if (d > h) h = d, apex = i;
    }
    if (h <= kTol) break;  // n_F . x = h separates the origin (weakly): not force closure
    if (h - bf <= kTol) {  // F is a hull facet and the nearest one
      if (bf > kTol) {
        out.force_closure = true;
        out.epsilon = bf;
        out.worst_direction = nf;
      }
      break;
    }
    // Insert `apex`: find the facets visible from it (connected, starting at F).
    const Wrench& p = w[apex];
    const std::uint32_t stamp = ++data.stamp_;
    auto& stack = data.stack_;
    auto& visible = data.visible_;
    auto& horizon = data.horizon_;
    stack.clear();
    visible.clear();
    horizon.clear();
    facets[fi].stamp = stamp;
    facets[fi].visible = true;
    stack.push_back(fi);
    while (!stack.empty()) {
      const int vi = stack.back();
      stack.pop_back();
      visible.push_back(vi);
      for (int k = 0; k < 6; ++k) {
        const int gi = facets[vi].adj[k];
        WrenchHullData::Facet& g = facets[gi];
        if (g.stamp != stamp) {
          g.stamp = stamp;
          g.visible = g.n.dot(p) - g.b > kTol;
          if (g.visible) stack.push_back(gi);
        }
        if (!g.visible) horizon.emplace_back(vi, k);
      }
    }
    // One new facet per horizon ridge: the visible facet's vertices with v[k] -> apex.
    auto& new_facets = data.new_facets_;
    auto& keys = data.keys_;
    new_facets.clear();
    keys.clear();
    for (const auto& [vi, k] : horizon) {
      WrenchHullData::Facet f;
      f.v = facets[vi].v;
      f.v[k] = apex;
      f.adj = facets[vi].adj;  // only adj[k] is meaningful; the others are matched below
      const int gi = facets[vi].adj[k];
      if (!PlaneThroughRidge(w.data(), f.v, k, facets[vi].n, facets[gi].n, interior, f.n, f.b)) return Fallback(w);
      f.stamp = stamp;
      f.visible = false;
      f.alive = true;
      const int ni = static_cast<int>(facets.size());
      facets.push_back(f);  // may reallocate: no references into `facets` are held here
      WrenchHullData::Facet& g = facets[gi];
      for (int l = 0; l < 6; ++l)
        if (g.adj[l] == vi) g.adj[l] = ni;
      new_facets.push_back(ni);
      for (int s = 0; s < 6; ++s)
        if (s != k) keys.push_back({PackRidgeKey(f.v, s, k), ni, s});
    }
    for (int vi : visible) facets[vi].alive = false;
    // Pair the new facets across the ridges that contain the apex: every such ridge is shared
    // by exactly two new facets (else the hull is degenerate here: Qhull takes over). Keys
    // are matched in a hash table: the same pairs as sorting them, in O(keys).
    if (keys.size() % 2 != 0) return Fallback(w);
    std::size_t capacity = 16;
    while (capacity < 2 * keys.size()) capacity *= 2;
    auto& table = data.ridge_table_;
    if (table.size() < capacity) table.assign(capacity, {0u, 0});  // stamps start at 1
    auto& paired = data.paired_;
    paired.assign(keys.size(), false);
    const std::size_t mask = capacity - 1;
    std::size_t pairs = 0;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      std::size_t at = static_cast<std::size_t>((keys[i].key * 0x9E3779B97F4A7C15ull) >> 32) & mask;
      while (true) {
        auto& e = table[at];
        if (e.first != stamp) {
          e = {stamp, static_cast<int>(i)};
          break;
        }
        const auto j = static_cast<std::size_t>(e.second);
        if (keys[j].key == keys[i].key) {
          if (paired[j]) return Fallback(w);  // a third facet on one ridge
          paired[j] = paired[i] = true;
          facets[keys[i].facet].adj[keys[i].slot] = keys[j].facet;
          facets[keys[j].facet].adj[keys[j].slot] = keys[i].facet;
          ++pairs;
          break;
        }
        at = (at + 1) & mask;
      }
    }
    if (2 * pairs != keys.size()) return Fallback(w);
    for (int ni : new_facets) push_heap(ni);
  }
  out.num_facets = static_cast<int>(facets.size());
  return out;
}

}  // namespace imap::grasp
