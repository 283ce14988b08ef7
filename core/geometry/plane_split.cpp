#include "core/geometry/plane_split.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <string>

#include <fmt/format.h>

#include "core/common/check.h"
#include "core/geometry/triangulate_polygon.h"

// Thesis 4.3 (alg. 12 SPLIT) and 4.4.3 (alg. 14): label vertices by side,
// split edges and triangles, build the cap facets on the cross surface.

namespace imap::geometry {

Plane Plane::Through(const Eigen::Vector3d& point, const Eigen::Vector3d& normal) {
  const double len = normal.norm();
  IMAP_CHECK_ARG(std::isfinite(len) && len > 0.0,
                 fmt::format("Plane::Through: normal must be non-zero and finite, got ({}, {}, {})",
                             normal.x(), normal.y(), normal.z()));
  const Eigen::Vector3d n = normal / len;
  return Plane{n, n.dot(point)};
}

namespace {

using Tri = Eigen::Vector3i;

/// Key of the edge (a, b) in this order.
std::uint64_t Key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) | static_cast<std::uint32_t>(b);
}

/// Open-addressing hash from a 64-bit edge key to an int, linear probing, grows at half load.
class EdgeMap {
 public:
  explicit EdgeMap(std::size_t expected = 64) { Reset(expected); }
  void Reset(std::size_t expected) {
    std::size_t cap = 16;
    while (cap < 2 * expected) cap *= 2;
    keys_.assign(cap, kEmpty);
    values_.resize(cap);
    SetShift();
    size_ = 0;
  }
  /// Slot of `key`: its value, or -1 when absent (then Insert at that slot).
  int Find(std::uint64_t key) const {
    for (std::size_t i = Hash(key);; i = (i + 1) & (keys_.size() - 1)) {
      if (keys_[i] == key) return values_[i];
      if (keys_[i] == kEmpty) return -1;
    }
  }
  void Insert(std::uint64_t key, int value) {
    if (2 * (size_ + 1) > keys_.size()) Grow();
    std::size_t i = Hash(key);
    while (keys_[i] != kEmpty && keys_[i] != key) i = (i + 1) & (keys_.size() - 1);
    if (keys_[i] == kEmpty) ++size_;
    keys_[i] = key;
    values_[i] = value;
  }

 private:
  static constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
  std::size_t Hash(std::uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_);
  }
  void Grow() {
    std::vector<std::uint64_t> keys = std::move(keys_);
    std::vector<int> values = std::move(values_);
    keys_.assign(keys.size() * 2, kEmpty);
    values_.assign(keys.size() * 2, 0);
    SetShift();
    size_ = 0;
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] != kEmpty) Insert(keys[i], values[i]);
    }
  }
  // Fibonacci hashing keeps the top bits of the product.
  void SetShift() {
    shift_ = 64;
    for (std::size_t c = keys_.size(); c > 1; c >>= 1) --shift_;
  }
  std::vector<std::uint64_t> keys_;
  std::vector<int> values_;
  std::size_t size_ = 0;
  int shift_ = 60;
};

/// A triangle that straddles the plane: where its fragments are and its section segment.
struct Straddle {
  int triangle;
  int below_begin, below_count;
  int above_begin, above_count;
  int seg_from, seg_to;  ///< the segment as a cap edge (counter-clockwise seen from +n)
};

/// A polygon of the section: an outer loop and its holes (indices into loops).
struct Region {
  int outer;
  std::vector<int> holes;
};

/// Everything computed once per call; kept per thread so that large buffers are reused.
struct Work {
  const Mesh* mesh = nullptr;
  int nv = 0;  ///< input vertices; global point ids >= nv are crossing points
  Eigen::Vector3d n, e1, e2, origin;
  std::vector<Eigen::Vector3d> extra;  ///< crossing points, global id nv + k
  std::vector<std::int8_t> side;       ///< per input vertex: -1 below, 0 on plane, +1 above
  std::vector<double> dist;            ///< per input vertex: signed distance [m]
  std::vector<int> remap;
  std::vector<std::pair<int, int>> below_edges;
  EdgeMap crossing;
  std::vector<Tri> below, above;        ///< faces by side (global point ids)
  std::vector<Straddle> straddles;
  std::vector<std::pair<int, int>> cap_edges;  ///< section edges, cap orientation
  std::vector<std::vector<int>> loops;         ///< closed loops of global ids (cap orientation)
  std::vector<double> loop_signed_area;
  std::vector<Region> regions;
  std::vector<std::vector<Tri>> region_caps;  ///< per region, counter-clockwise from +n
  int open_chains = 0;
  bool caps_complete = true;
  /// Snapped points may sit up to the snap tolerance off the plane and off straight
  /// section edges: within twice that, boundary points count as collinear [m].
  double collinear_tolerance = 0.0;

  void Clear() {
    extra.clear();
    below.clear();
    above.clear();
    straddles.clear();
    cap_edges.clear();
    loops.clear();
    loop_signed_area.clear();
    regions.clear();
    region_caps.clear();
    below_edges.clear();
    open_chains = 0;
    caps_complete = true;
  }
  int num_points() const { return nv + static_cast<int>(extra.size()); }
  const Eigen::Vector3d& P(int g) const { return g < nv ? mesh->vertices[g] : extra[g - nv]; }
  Eigen::Vector2d To2d(int g) const {
    const Eigen::Vector3d d = P(g) - origin;
    return {d.dot(e1), d.dot(e2)};
  }
};

int CrossingPoint(Work& w, int a, int b) {
  if (a > b) std::swap(a, b);  // same arithmetic whichever triangle asks first
  const std::uint64_t key = Key(a, b);
  const int found = w.crossing.Find(key);
  if (found >= 0) return found;
  const double t = w.dist[a] / (w.dist[a] - w.dist[b]);
  const int id = w.num_points();
  const Eigen::Vector3d& pa = w.mesh->vertices[a];
  w.extra.push_back(pa + t * (w.mesh->vertices[b] - pa));
  w.crossing.Insert(key, id);
  return id;
}

/// Labels and splits every triangle (thesis 4.4.3 "propagation and label", "split edges and triangles").
void SplitTriangles(Work& w) {
  const Mesh& mesh = *w.mesh;
  w.crossing.Reset(64);
  auto& below_edges = w.below_edges;  // on-plane edges of below faces, as in the faces
  auto add_on_plane_edges = [&](const Tri& t) {
    for (int k = 0; k < 3; ++k) {
      if (w.side[t[k]] == 0 && w.side[t[(k + 1) % 3]] == 0) below_edges.emplace_back(t[k], t[(k + 1) % 3]);
    }
  };
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Tri& t = mesh.triangles[f];
    const int s0 = w.side[t[0]], s1 = w.side[t[1]], s2 = w.side[t[2]];
    const bool has_below = s0 < 0 || s1 < 0 || s2 < 0;
    const bool has_above = s0 > 0 || s1 > 0 || s2 > 0;
    if (!has_above || !has_below) {
      bool to_below = !has_above;
      if (!has_above && !has_below) to_below = mesh.FaceCross(f).dot(w.n) >= 0.0;  // in the plane
      if (to_below) {
        w.below.push_back(t);
        if ((s0 == 0) + (s1 == 0) + (s2 == 0) >= 2) add_on_plane_edges(t);
      } else {
        w.above.push_back(t);
      }
      continue;
    }
    Straddle st{f, static_cast<int>(w.below.size()), 0, static_cast<int>(w.above.size()), 0, -1, -1};
    auto emit = [&](int s, const Tri& tri) { (s < 0 ? w.below : w.above).push_back(tri); };
    const int zero = s0 == 0 ? 0 : s1 == 0 ? 1 : s2 == 0 ? 2 : -1;
    if (zero >= 0) {
      // (o, p, q) with p and q on opposite sides: one crossing point x on p-q.
      const int o = t[zero], p = t[(zero + 1) % 3], q = t[(zero + 2) % 3];
      const int x = CrossingPoint(w, p, q);
      emit(w.side[p], Tri(o, p, x));
      emit(w.side[q], Tri(o, x, q));
      if (w.side[p] < 0) {
        st.seg_from = o, st.seg_to = x;  // below face has x->o
      } else {
        st.seg_from = x, st.seg_to = o;
      }
    } else {
      // The lone corner l and the two others p, q: crossing points x on l-p, y on q-l.
      const int lone = s0 == s1 ? 2 : s0 == s2 ? 1 : 0;
      const int l = t[lone], p = t[(lone + 1) % 3], q = t[(lone + 2) % 3];
      const int x = CrossingPoint(w, l, p);
      const int y = CrossingPoint(w, q, l);
      const int sl = w.side[l], so = w.side[p];
      emit(sl, Tri(l, x, y));
      // The quad x-p-q-y: cut along its shorter diagonal.
      if ((w.P(q) - w.P(x)).squaredNorm() <= (w.P(y) - w.P(p)).squaredNorm()) {
        emit(so, Tri(x, p, q));
        emit(so, Tri(x, q, y));
      } else {
        emit(so, Tri(x, p, y));
        emit(so, Tri(p, q, y));
      }
      if (sl < 0) {
        st.seg_from = y, st.seg_to = x;  // below face has x->y
      } else {
        st.seg_from = x, st.seg_to = y;
      }
    }
    st.below_count = static_cast<int>(w.below.size()) - st.below_begin;
    st.above_count = static_cast<int>(w.above.size()) - st.above_begin;
    below_edges.emplace_back(st.seg_to, st.seg_from);
    w.straddles.push_back(st);
  }
  // The below half's boundary: on-plane edges not cancelled by a reverse twin.
  std::sort(below_edges.begin(), below_edges.end(), [](const auto& a, const auto& b) {
    const auto ka = std::minmax(a.first, a.second), kb = std::minmax(b.first, b.second);
    return ka != kb ? ka < kb : a < b;
  });
  for (std::size_t i = 0; i < below_edges.size();) {
    const auto key = std::minmax(below_edges[i].first, below_edges[i].second);
    int net = 0;  // (+1 for lo->hi)
    std::size_t j = i;
    for (; j < below_edges.size() && std::minmax(below_edges[j].first, below_edges[j].second) == key; ++j) {
      net += below_edges[j].first == key.first ? 1 : -1;
    }
    for (int k = 0; k < std::abs(net); ++k) {
      // Cap edges run opposite to the below faces' edges.
      if (net > 0) {
        w.cap_edges.emplace_back(key.second, key.first);
      } else {
        w.cap_edges.emplace_back(key.first, key.second);
      }
    }
    i = j;
  }
}

/// Chains the cap edges into closed loops; at a vertex with several exits the
/// sharpest left turn keeps each loop hugging one region.
void ChainLoops(Work& w) {
  auto& edges = w.cap_edges;
  std::sort(edges.begin(), edges.end());
  std::vector<char> used(edges.size(), 0);
  auto first_from = [&](int v) {
    return static_cast<std::size_t>(
        std::lower_bound(edges.begin(), edges.end(), std::make_pair(v, std::numeric_limits<int>::min())) -
        edges.begin());
  };
  for (std::size_t e0 = 0; e0 < edges.size(); ++e0) {
    if (used[e0]) continue;
    std::vector<int> loop;
    used[e0] = 1;
    std::size_t e = e0;
    bool closed = false;
    while (true) {
      loop.push_back(edges[e].first);
      const int v = edges[e].second;
      const Eigen::Vector2d pv = w.To2d(v);
      const Eigen::Vector2d din = pv - w.To2d(edges[e].first);
      std::size_t best = edges.size();
      double best_angle = -std::numeric_limits<double>::infinity();
      for (std::size_t c = first_from(v); c < edges.size() && edges[c].first == v; ++c) {
        if (used[c] && c != e0) continue;
        const Eigen::Vector2d d = w.To2d(edges[c].second) - pv;
        const double angle = std::atan2(din.x() * d.y() - din.y() * d.x(), din.dot(d));
        if (angle > best_angle) best_angle = angle, best = c;
      }
      if (best == edges.size()) break;  // dead end: open chain
      if (best == e0) {
        closed = true;
        break;
      }
      used[best] = 1;
      e = best;
    }
    if (closed && loop.size() >= 3) {
      w.loops.push_back(std::move(loop));
    } else {
      ++w.open_chains;
    }
  }
  if (w.open_chains > 0) w.caps_complete = false;
}

/// Twice-signed-area-free point-in-polygon (crossing number) in the plane frame.
bool InsideLoop(const Work& w, const std::vector<int>& loop, const Eigen::Vector2d& p) {
  bool inside = false;
  Eigen::Vector2d a = w.To2d(loop.back());
  for (const int g : loop) {
    const Eigen::Vector2d b = w.To2d(g);
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x) inside = !inside;
    }
    a = b;
  }
  return inside;
}

/// Outer loops (positive area) and holes (negative), each hole under the
/// smallest outer loop that contains it; then one cap per region.
void BuildRegions(Work& w) {
  const int nl = static_cast<int>(w.loops.size());
  w.loop_signed_area.resize(nl);
  for (int l = 0; l < nl; ++l) {
    double a2 = 0.0;
    const auto& loop = w.loops[l];
    Eigen::Vector2d a = w.To2d(loop.back());
    for (const int g : loop) {
      const Eigen::Vector2d b = w.To2d(g);
      a2 += a.x() * b.y() - a.y() * b.x();
      a = b;
    }
    w.loop_signed_area[l] = 0.5 * a2;
  }
  std::vector<int> region_of(nl, -1);
  for (int l = 0; l < nl; ++l) {
    if (w.loop_signed_area[l] > 0.0) {
      region_of[l] = static_cast<int>(w.regions.size());
      w.regions.push_back({l, {}});
    }
  }
  for (int l = 0; l < nl; ++l) {
    if (w.loop_signed_area[l] > 0.0) continue;
    const Eigen::Vector2d p = w.To2d(w.loops[l][0]);
    int best = -1;
    for (int o = 0; o < nl; ++o) {
      if (w.loop_signed_area[o] <= 0.0) continue;
      if (best >= 0 && w.loop_signed_area[o] >= w.loop_signed_area[best]) continue;
      if (InsideLoop(w, w.loops[o], p)) best = o;
    }
    if (best < 0) {
      w.caps_complete = false;  // a hole outside every outer loop: inconsistent input
      continue;
    }
    region_of[l] = region_of[best];
    w.regions[region_of[best]].holes.push_back(l);
  }
  // Triangulate each region in a local numbering of its points.
  PolygonTriangulationScratch scratch;
  std::vector<Eigen::Vector2d> pts;
  std::vector<int> global;
  std::vector<std::vector<int>> local_loops;
  std::vector<Tri> tris;
  w.region_caps.resize(w.regions.size());
  for (std::size_t r = 0; r < w.regions.size(); ++r) {
    pts.clear();
    global.clear();
    local_loops.clear();
    auto add_loop = [&](int l) {
      local_loops.emplace_back();
      for (const int g : w.loops[l]) {
        local_loops.back().push_back(static_cast<int>(pts.size()));
        pts.push_back(w.To2d(g));
        global.push_back(g);
      }
    };
    add_loop(w.regions[r].outer);
    for (const int h : w.regions[r].holes) add_loop(h);
    tris.clear();
    if (!TriangulatePolygon(pts, local_loops, tris, scratch, w.collinear_tolerance)) w.caps_complete = false;
    auto& cap = w.region_caps[r];
    cap.reserve(tris.size());
    for (const Tri& t : tris) cap.emplace_back(global[t[0]], global[t[1]], global[t[2]]);
  }
}

/// Copies the faces into a mesh with its own compact vertex numbering.
void Compact(const Work& w, const std::vector<const std::vector<Tri>*>& lists, std::vector<int>& remap,
             const std::vector<int>* alias, Mesh& out) {
  std::fill(remap.begin(), remap.end(), -1);
  out.vertices.clear();
  out.triangles.clear();
  std::size_t total = 0;
  for (const auto* l : lists) total += l->size();
  out.triangles.reserve(total);
  out.vertices.reserve(total / 2 + 16);  // V ~ F / 2 for a closed surface
  for (const auto* l : lists) {
    for (const Tri& t : *l) {
      Tri m;
      for (int k = 0; k < 3; ++k) {
        const int g = t[k];
        if (remap[g] < 0) {
          remap[g] = out.num_vertices();
          out.vertices.push_back(w.P(alias != nullptr ? (*alias)[g] : g));
        }
        m[k] = remap[g];
      }
      out.triangles.push_back(m);
    }
  }
}

void FillLoops(const Work& w, const std::vector<char>& region_cut, PlaneSplitResult& result) {
  std::vector<int> loop_index(w.loops.size(), -1);
  std::vector<int> region_of(w.loops.size(), -1);
  for (std::size_t r = 0; r < w.regions.size(); ++r) {
    region_of[w.regions[r].outer] = static_cast<int>(r);
    for (const int h : w.regions[r].holes) region_of[h] = static_cast<int>(r);
  }
  for (std::size_t l = 0; l < w.loops.size(); ++l) {
    if (region_of[l] < 0) continue;  // orphan hole, reported through caps_complete
    loop_index[l] = static_cast<int>(result.loops.size());
    SectionLoop loop;
    for (const int g : w.loops[l]) loop.points.push_back(w.P(g));
    loop.is_hole = w.loop_signed_area[l] < 0.0;
    loop.area = std::abs(w.loop_signed_area[l]);
    loop.cut = region_cut[region_of[l]] != 0;
    result.loops.push_back(std::move(loop));
  }
  for (std::size_t l = 0; l < w.loops.size(); ++l) {
    if (loop_index[l] >= 0 && result.loops[loop_index[l]].is_hole) {
      result.loops[loop_index[l]].parent = loop_index[w.regions[region_of[l]].outer];
    }
  }
  result.section_loops = static_cast<int>(result.loops.size());
  result.section_area = 0.0;
  for (const auto& loop : result.loops) {
    result.loop_areas.push_back(loop.area);
    if (loop.cut) result.section_area += loop.is_hole ? -loop.area : loop.area;
  }
}

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

/// Distance in the plane from p to the region (0 inside it).
double RegionDistance(const Work& w, const Region& region, const Eigen::Vector2d& p) {
  bool inside = InsideLoop(w, w.loops[region.outer], p);
  for (const int h : region.holes) inside = inside && !InsideLoop(w, w.loops[h], p);
  if (inside) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  auto scan = [&](int l) {
    const auto& loop = w.loops[l];
    Eigen::Vector2d a = w.To2d(loop.back());
    for (const int g : loop) {
      const Eigen::Vector2d b = w.To2d(g);
      const Eigen::Vector2d ab = b - a;
      const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
      best = std::min(best, (a + t * ab - p).norm());
      a = b;
    }
  };
  scan(region.outer);
  for (const int h : region.holes) scan(h);
  return best;
}

/// Thesis alg. 14: cut the section polygon nearest to `through` first; while the
/// part stays in one piece, cut the next nearest one.
PlaneSplitResult SplitOneLoop(Work& w, const Eigen::Vector3d& through, bool until_separated) {
  const int nr = static_cast<int>(w.regions.size());
  const int g_count = w.num_points();
  // Regions by distance from the point.
  const Eigen::Vector2d p((through - w.origin).dot(w.e1), (through - w.origin).dot(w.e2));
  std::vector<double> region_dist(nr);
  for (int r = 0; r < nr; ++r) region_dist[r] = RegionDistance(w, w.regions[r], p);
  std::vector<int> order(nr);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return region_dist[a] < region_dist[b]; });
  // Which region each section edge, hence each straddling triangle, belongs to.
  std::vector<int> region_of_loop(w.loops.size(), -1);
  for (int r = 0; r < nr; ++r) {
    region_of_loop[w.regions[r].outer] = r;
    for (const int h : w.regions[r].holes) region_of_loop[h] = r;
  }
  EdgeMap edge_region(w.cap_edges.size() + 16);
  for (std::size_t l = 0; l < w.loops.size(); ++l) {
    const auto& loop = w.loops[l];
    for (std::size_t i = 0; i < loop.size(); ++i) {
      edge_region.Insert(Key(loop[i], loop[(i + 1) % loop.size()]), region_of_loop[l]);
    }
  }
  std::vector<int> straddle_region(w.straddles.size());
  for (std::size_t s = 0; s < w.straddles.size(); ++s) {
    straddle_region[s] = edge_region.Find(Key(w.straddles[s].seg_from, w.straddles[s].seg_to));
  }
  std::vector<char> region_cut(nr, 0);
  std::vector<int> upper(g_count), parent, alias;
  std::vector<char> below_keep, above_keep;
  std::vector<Tri> faces;
  const int seed = w.loops[w.regions[order[0]].outer][0];
  bool separated = false;
  int root_below = -1;
  for (int k = 0; k < nr; ++k) {
    region_cut[order[k]] = 1;
    // Section points of cut regions get a second copy for the upper side.
    std::iota(upper.begin(), upper.end(), 0);
    alias.resize(g_count);
    std::iota(alias.begin(), alias.end(), 0);
    for (int r = 0; r < nr; ++r) {
      if (!region_cut[r]) continue;
      auto dup = [&](int l) {
        for (const int g : w.loops[l]) {
          if (upper[g] != g) continue;
          upper[g] = static_cast<int>(alias.size());
          alias.push_back(g);
        }
      };
      dup(w.regions[r].outer);
      for (const int h : w.regions[r].holes) dup(h);
    }
    below_keep.assign(w.below.size(), 1);
    above_keep.assign(w.above.size(), 1);
    faces.clear();
    for (std::size_t s = 0; s < w.straddles.size(); ++s) {
      const int r = straddle_region[s];
      if (r >= 0 && region_cut[r]) continue;
      const Straddle& st = w.straddles[s];
      std::fill_n(below_keep.begin() + st.below_begin, st.below_count, 0);
      std::fill_n(above_keep.begin() + st.above_begin, st.above_count, 0);
      faces.push_back(w.mesh->triangles[st.triangle]);  // left whole
    }
    for (std::size_t f = 0; f < w.below.size(); ++f) {
      if (below_keep[f]) faces.push_back(w.below[f]);
    }
    for (std::size_t f = 0; f < w.above.size(); ++f) {
      if (above_keep[f]) faces.emplace_back(upper[w.above[f][0]], upper[w.above[f][1]], upper[w.above[f][2]]);
    }
    for (int r = 0; r < nr; ++r) {
      if (!region_cut[r]) continue;
      for (const Tri& t : w.region_caps[r]) {
        faces.push_back(t);
        faces.emplace_back(upper[t[0]], upper[t[2]], upper[t[1]]);
      }
    }
    parent.resize(alias.size());
    std::iota(parent.begin(), parent.end(), 0);
    for (const Tri& t : faces) {
      const int a = Find(parent, t[0]);
      parent[Find(parent, t[1])] = a;
      parent[Find(parent, t[2])] = a;
    }
    root_below = Find(parent, seed);
    separated = root_below != Find(parent, upper[seed]);
    if (separated || !until_separated) break;
  }
  PlaneSplitResult result;
  result.open_chains = w.open_chains;
  result.caps_complete = w.caps_complete;
  std::vector<Tri> lower_faces, upper_faces;
  for (const Tri& t : faces) (Find(parent, t[0]) == root_below || !separated ? lower_faces : upper_faces).push_back(t);
  std::vector<int> remap(alias.size());
  Compact(w, {&lower_faces}, remap, &alias, result.below);
  Compact(w, {&upper_faces}, remap, &alias, result.above);
  result.outcome = separated ? PlaneSplitResult::Outcome::kSplit : PlaneSplitResult::Outcome::kNotSeparated;
  FillLoops(w, region_cut, result);
  return result;
}

}  // namespace

PlaneSplitResult SplitMeshByPlane(const Mesh& mesh, const Plane& plane, const PlaneSplitOptions& options) {
  PlaneSplitResult result;
  SplitMeshByPlane(mesh, plane, options, result);
  return result;
}

void SplitMeshByPlane(const Mesh& mesh, const Plane& plane, const PlaneSplitOptions& options,
                      PlaneSplitResult& result) {
  const double len = plane.normal.norm();
  IMAP_CHECK_ARG(std::isfinite(len) && len > 0.0,
                 fmt::format("SplitMeshByPlane: plane.normal must be non-zero and finite, got ({}, {}, {})",
                             plane.normal.x(), plane.normal.y(), plane.normal.z()));
  IMAP_CHECK_ARG(std::isfinite(plane.offset),
                 fmt::format("SplitMeshByPlane: plane.offset must be finite, got {}", plane.offset));
  IMAP_CHECK_ARG(std::isfinite(options.snap_tolerance) && options.snap_tolerance >= 0.0,
                 fmt::format("SplitMeshByPlane: snap_tolerance must be finite and >= 0, got {}",
                             options.snap_tolerance));
  if (options.only_loop_through) {
    IMAP_CHECK_ARG(options.only_loop_through->allFinite(),
                   "SplitMeshByPlane: only_loop_through must be finite");
  }
  const int nv = mesh.num_vertices();
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Tri& t = mesh.triangles[f];
    IMAP_CHECK_ARG(t.minCoeff() >= 0 && t.maxCoeff() < nv,
                   fmt::format("SplitMeshByPlane: triangle {} = ({}, {}, {}) indexes outside the {} vertices",
                               f, t[0], t[1], t[2], nv));
  }
  thread_local Work w;  // per-thread scratch: no page faults for the big buffers on repeated calls
  w.Clear();
  w.mesh = &mesh;
  w.nv = nv;
  w.n = plane.normal / len;
  const double offset = plane.offset / len;
  w.e1 = w.n.unitOrthogonal();
  w.e2 = w.n.cross(w.e1);
  const Aabb box = mesh.CalcBoundingBox();
  const Eigen::Vector3d c = box.empty() ? Eigen::Vector3d::Zero() : box.center();
  w.origin = c - (w.n.dot(c) - offset) * w.n;
  const double tol = options.snap_tolerance * box.diagonal();
  w.collinear_tolerance = 2.0 * tol;
  w.side.resize(nv);
  w.dist.resize(nv);
  std::vector<double>& dist = w.dist;
  bool any_below = false, any_above = false;
  for (int i = 0; i < nv; ++i) {
    IMAP_CHECK_ARG(mesh.vertices[i].allFinite(),
                   fmt::format("SplitMeshByPlane: vertex {} is not finite", i));
    dist[i] = w.n.dot(mesh.vertices[i]) - offset;
    w.side[i] = dist[i] < -tol ? -1 : dist[i] > tol ? 1 : 0;
  }
  for (const Tri& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      any_below |= w.side[t[k]] < 0;
      any_above |= w.side[t[k]] > 0;
    }
  }
  result.below.vertices.clear();
  result.below.triangles.clear();
  result.above.vertices.clear();
  result.above.triangles.clear();
  result.section_loops = 0;
  result.section_area = 0.0;
  result.loop_areas.clear();
  result.loops.clear();
  result.open_chains = 0;
  result.caps_complete = true;
  std::vector<int>& remap = w.remap;
  remap.resize(nv);
  if (!any_below || !any_above) {
    // The plane misses or only touches the mesh: all on one side (all in the plane counts as below).
    result.outcome = any_above ? PlaneSplitResult::Outcome::kAllAbove : PlaneSplitResult::Outcome::kAllBelow;
    Compact(w, {&mesh.triangles}, remap, nullptr, any_above ? result.above : result.below);
    return;
  }
  SplitTriangles(w);
  ChainLoops(w);
  BuildRegions(w);
  if (options.only_loop_through && w.regions.size() > 1) {
    result = SplitOneLoop(w, *options.only_loop_through, options.cut_until_separated);
    return;
  }
  result.outcome = PlaneSplitResult::Outcome::kSplit;
  result.open_chains = w.open_chains;
  result.caps_complete = w.caps_complete;
  std::vector<Tri> cap;
  for (const auto& rc : w.region_caps) cap.insert(cap.end(), rc.begin(), rc.end());
  remap.assign(w.num_points(), -1);
  Compact(w, {&w.below, &cap}, remap, nullptr, result.below);
  Compact(w, {&w.above}, remap, nullptr, result.above);
  // Append the flipped cap with the same remap (above's numbering is still in `remap`).
  for (const Tri& t : cap) {
    Tri m;
    for (int k = 0; k < 3; ++k) {
      const int g = t[k];
      if (remap[g] < 0) {
        remap[g] = result.above.num_vertices();
        result.above.vertices.push_back(w.P(g));
      }
      m[k] = remap[g];
    }
    result.above.triangles.emplace_back(m[0], m[2], m[1]);
  }
  FillLoops(w, std::vector<char>(w.regions.size(), 1), result);
}

}  // namespace imap::geometry
