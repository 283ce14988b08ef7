#include "core/geometry/hull.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <map>
#include <string>
#include <utility>

// Qhull through its reentrant C API on an orgQhull::QhullQh instance. Debian 12's
// orgQhull::Qhull headers do not compile as C++20 (template-id constructors, DR 2237),
// but QhullQh does; it must be the qhT we run on, because once libqhullcpp is loaded
// its qh_fprintf replaces qhull_r's and exits the process for a plain qhT. With a
// QhullQh, Qhull's messages go to its message buffer (or our FILE*), never stdout.
extern "C" {
#include <libqhull_r/qhull_ra.h>
}
#include <libqhullcpp/QhullQh.h>

#include <csetjmp>
#include <memory>

#include "core/common/check.h"
#include "core/geometry/mass_properties.h"

namespace imap::geometry {
namespace {

// Qhull's triangulated output: oriented triangles (input point ids), each
// tagged with the merged planar facet ("group") it came from.
struct RawHull {
  std::vector<std::array<int, 3>> triangles;
  std::vector<int> group_of_triangle;
  std::vector<Eigen::Vector4d> planes;  // per group: (n, d), n·x = d
};

// Throws InvalidArgument unless `points` spans 3-D by more than `tol` [m]:
// farthest point from p0, then from the line, then from the plane.
void CheckSpans3d(const std::vector<Eigen::Vector3d>& points, double tol) {
  const Eigen::Vector3d& p0 = points[0];
  auto farthest = [&](auto&& distance) {
    int best = 0;
    double best_d = -1.0;
    for (int i = 0; i < static_cast<int>(points.size()); ++i) {
      const double d = distance(points[i]);
      if (d > best_d) best = i, best_d = d;
    }
    return std::pair(best, best_d);
  };
  const auto [i1, d1] = farthest([&](const Eigen::Vector3d& p) { return (p - p0).norm(); });
  IMAP_CHECK_ARG(d1 > tol, fmt::format("convex hull needs 4 non-coplanar points; all {} points coincide",
                                       points.size()));
  const Eigen::Vector3d u = (points[i1] - p0) / d1;
  const auto [i2, d2] = farthest([&](const Eigen::Vector3d& p) { return (p - p0).cross(u).norm(); });
  IMAP_CHECK_ARG(d2 > tol, fmt::format("convex hull needs 4 non-coplanar points; all {} points are collinear",
                                       points.size()));
  const Eigen::Vector3d n = u.cross(points[i2] - p0).normalized();
  const auto [i3, d3] = farthest([&](const Eigen::Vector3d& p) { return std::abs((p - p0).dot(n)); });
  IMAP_CHECK_ARG(d3 > tol,
                 fmt::format("convex hull needs 4 non-coplanar points; all {} points are coplanar (within {} m)",
                             points.size(), tol));
}

// Collects what Qhull writes to its error stream (an in-memory FILE*).
class MemoryStream {
 public:
  MemoryStream() : file_(open_memstream(&buffer_, &size_)) {}
  ~MemoryStream() {
    if (file_ != nullptr) std::fclose(file_);
    std::free(buffer_);
  }
  MemoryStream(const MemoryStream&) = delete;
  MemoryStream& operator=(const MemoryStream&) = delete;
  FILE* file() const { return file_; }
  std::string Text() {
    if (file_ != nullptr) std::fflush(file_);
    return buffer_ != nullptr ? std::string(buffer_, size_) : std::string();
  }

 private:
  char* buffer_ = nullptr;
  size_t size_ = 0;
  FILE* file_ = nullptr;
};

// qh_new_qhull without its re-initialisation of qh (which would clear
// QhullQh's ISqhullQh): errors longjmp back here and become a return code.
// Only C calls and trivially destructible locals between setjmp and longjmp.
int BuildHull(qhT* qh, int num_points, coordT* coords, char* command) {
  const int exitcode = setjmp(qh->errexit);
  if (exitcode == 0) {
    qh->NOerrexit = False;
    qh_initflags(qh, command);
    qh_init_B(qh, coords, num_points, 3, False);
    qh_qhull(qh);
    qh_check_output(qh);
    qh_prepare_output(qh);  // applies "Qt"
  }
  qh->NOerrexit = True;
  return exitcode;
}

RawHull RunQhull(const std::vector<Eigen::Vector3d>& points, double tol) {
  std::vector<coordT> coords(3 * points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    for (int k = 0; k < 3; ++k) coords[3 * i + k] = points[i][k];
  }
  // Qt: triangulated output; C-tol: pre-merge facets coplanar within tol.
  std::string command = fmt::format("qhull Qt C-{:.17g}", tol);
  MemoryStream err;
  const auto qhull = std::make_unique<orgQhull::QhullQh>();  // frees Qhull's memory when it ends
  qhT* qh = qhull.get();
  if (err.file() != nullptr) qh->ferr = qh->qhmem.ferr = err.file();
  const int exitcode = BuildHull(qh, static_cast<int>(points.size()), coords.data(), command.data());
  if (exitcode != 0) {
    // Qhull's first line names the error (e.g. "QH6154 ... Initial simplex is flat ...").
    std::string message = qhull->qhullMessage() + err.Text();
    message = message.substr(0, message.find('\n'));
    while (!message.empty() && std::isspace(static_cast<unsigned char>(message.back()))) message.pop_back();
    throw InvalidArgument(
        fmt::format("convex hull of {} points failed (Qhull code {}): {}", points.size(), exitcode, message));
  }
  RawHull raw;
  std::map<unsigned, int> group_of_owner;
  facetT* facet = nullptr;
  FORALLfacets {
    const facetT* owner = facet->tricoplanar && facet->f.triowner != nullptr ? facet->f.triowner : facet;
    const auto [it, inserted] = group_of_owner.emplace(owner->id, static_cast<int>(raw.planes.size()));
    if (inserted) {
      // Qhull's hyperplane: n·x + offset = 0, n unit and outward.
      raw.planes.emplace_back(owner->normal[0], owner->normal[1], owner->normal[2], -owner->offset);
    }
    IMAP_DEMAND(qh_setsize(qh, facet->vertices) == 3);
    std::array<int, 3> t;
    for (int k = 0; k < 3; ++k) {
      t[k] = qh_pointid(qh, static_cast<vertexT*>(facet->vertices->e[k].p)->point);
    }
    // A simplicial facet's orientation is its toporient flag (qh_facet3vertex);
    // which way round is fixed below from the best-conditioned triangle.
    if (facet->toporient) std::swap(t[0], t[1]);
    raw.triangles.push_back(t);
    raw.group_of_triangle.push_back(it->second);
  }
  // Orientation is consistent across the hull; make it counter-clockwise seen
  // from outside by checking the largest triangle against its outward normal.
  double best_area = -1.0, best_dot = 0.0;
  for (size_t f = 0; f < raw.triangles.size(); ++f) {
    const auto& t = raw.triangles[f];
    const Eigen::Vector3d cross = (points[t[1]] - points[t[0]]).cross(points[t[2]] - points[t[0]]);
    if (cross.norm() > best_area) {
      best_area = cross.norm();
      best_dot = cross.dot(raw.planes[raw.group_of_triangle[f]].head<3>());
    }
  }
  if (best_dot < 0.0) {
    for (auto& t : raw.triangles) std::swap(t[0], t[1]);
  }
  return raw;
}

// Directed edge key.
uint64_t EdgeKey(int a, int b) { return (static_cast<uint64_t>(a) << 32) | static_cast<uint32_t>(b); }

// Whether every directed edge of `triangles` appears once and its reverse once.
// Sorted keys rather than a hash map: no allocation per edge.
bool IsClosedManifold(const std::vector<Mesh::Triangle>& triangles) {
  std::vector<uint64_t> keys;
  keys.reserve(3 * triangles.size());
  for (const Mesh::Triangle& t : triangles) {
    for (int k = 0; k < 3; ++k) keys.push_back(EdgeKey(t[k], t[(k + 1) % 3]));
  }
  std::sort(keys.begin(), keys.end());
  if (std::adjacent_find(keys.begin(), keys.end()) != keys.end()) return false;
  return std::all_of(keys.begin(), keys.end(), [&](uint64_t key) {
    return std::binary_search(keys.begin(), keys.end(), (key << 32) | (key >> 32));
  });
}

// Per planar facet its outline (counter-clockwise about n, starting at its smallest
// vertex id), or empty when the facet's boundary is not one simple loop (then the raw
// triangulation is kept). Sorted vectors per facet rather than maps: facets are small.
std::vector<std::vector<int>> FacetOutlines(const RawHull& raw) {
  const int num_groups = static_cast<int>(raw.planes.size());
  std::vector<int> group_start(num_groups + 1, 0), group_tris(raw.triangles.size());
  for (const int g : raw.group_of_triangle) ++group_start[g + 1];
  for (int g = 0; g < num_groups; ++g) group_start[g + 1] += group_start[g];
  {
    std::vector<int> cursor(group_start.begin(), group_start.end() - 1);
    for (size_t t = 0; t < raw.triangles.size(); ++t) group_tris[cursor[raw.group_of_triangle[t]]++] = static_cast<int>(t);
  }
  std::vector<std::vector<int>> outlines(num_groups);
  std::vector<uint64_t> edges;
  std::vector<std::pair<int, int>> next;  // boundary edges (start, end), sorted by start
  for (int g = 0; g < num_groups; ++g) {
    edges.clear();
    for (int i = group_start[g]; i < group_start[g + 1]; ++i) {
      const auto& t = raw.triangles[group_tris[i]];
      for (int k = 0; k < 3; ++k) edges.push_back(EdgeKey(t[k], t[(k + 1) % 3]));
    }
    std::sort(edges.begin(), edges.end());
    next.clear();
    for (int i = group_start[g]; i < group_start[g + 1]; ++i) {
      const auto& t = raw.triangles[group_tris[i]];
      for (int k = 0; k < 3; ++k) {
        const int a = t[k], b = t[(k + 1) % 3];
        if (!std::binary_search(edges.begin(), edges.end(), EdgeKey(b, a))) next.emplace_back(a, b);
      }
    }
    std::sort(next.begin(), next.end());
    const bool simple = std::adjacent_find(next.begin(), next.end(), [](const auto& x, const auto& y) {
                          return x.first == y.first;
                        }) == next.end();  // one boundary edge leaves each vertex
    if (!simple || next.size() < 3) continue;
    auto successor = [&](int v) {  // end of the boundary edge leaving v, or -1
      const auto it = std::lower_bound(next.begin(), next.end(), std::pair(v, std::numeric_limits<int>::min()));
      return it != next.end() && it->first == v ? it->second : -1;
    };
    std::vector<int> loop = {next.front().first};
    while (loop.size() <= next.size()) {
      const int w = successor(loop.back());
      if (w < 0 || w == loop.front()) break;
      loop.push_back(w);
    }
    if (loop.size() == next.size() && successor(loop.back()) == loop.front()) outlines[g] = std::move(loop);
  }
  return outlines;
}

double DistanceToLine(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len = ab.norm();
  return len > 0.0 ? (p - a).cross(ab).norm() / len : (p - a).norm();
}

// Builds the hull mesh from the extreme points only: a vertex is dropped when it
// is collinear with its outline neighbours in every facet outline containing it
// (or lies on no outline: interior to a merged facet); each outline is then fanned.
// Falls back to Qhull's triangulation when the result would not be a closed manifold.
void BuildHullMesh(const RawHull& raw, const std::vector<Eigen::Vector3d>& points, double tol,
                   ConvexHull& hull, std::vector<std::vector<int>>& outlines) {
  outlines = FacetOutlines(raw);
  const int num_groups = static_cast<int>(raw.planes.size());
  const int n = static_cast<int>(points.size());
  std::vector<int> on_outlines(n, 0), collinear(n, 0);
  for (const auto& loop : outlines) {
    const int m = static_cast<int>(loop.size());
    for (int k = 0; k < m; ++k) {
      const int v = loop[k], u = loop[(k + m - 1) % m], w = loop[(k + 1) % m];
      ++on_outlines[v];
      if (DistanceToLine(points[v], points[u], points[w]) <= tol) ++collinear[v];
    }
  }
  std::vector<Mesh::Triangle> triangles;
  std::vector<int> facet_of_triangle;
  bool ok = std::all_of(outlines.begin(), outlines.end(), [](const auto& l) { return !l.empty(); });
  for (int g = 0; ok && g < num_groups; ++g) {
    std::vector<int> kept;
    for (const int v : outlines[g]) {
      if (on_outlines[v] > collinear[v]) kept.push_back(v);
    }
    ok = kept.size() >= 3;
    // Every dropped vertex must lie on the segment between its kept neighbours.
    for (size_t k = 0, j = 0; ok && k < outlines[g].size(); ++k) {
      const int v = outlines[g][k];
      if (v == kept[j % kept.size()]) {
        ++j;
        continue;
      }
      const int u = kept[(j + kept.size() - 1) % kept.size()], w = kept[j % kept.size()];
      ok = DistanceToLine(points[v], points[u], points[w]) <= tol;
    }
    for (size_t k = 1; ok && k + 1 < kept.size(); ++k) {
      triangles.emplace_back(kept[0], kept[k], kept[k + 1]);
      facet_of_triangle.push_back(g);
    }
    outlines[g] = std::move(kept);
  }
  if (!ok || !IsClosedManifold(triangles)) {
    triangles.clear();
    facet_of_triangle = raw.group_of_triangle;
    for (const auto& t : raw.triangles) triangles.emplace_back(t[0], t[1], t[2]);
    outlines.assign(num_groups, {});
  }
  // Compact to the used points, ascending.
  std::vector<int> new_index(n, -1);
  for (const auto& t : triangles) {
    for (int k = 0; k < 3; ++k) new_index[t[k]] = 0;
  }
  for (int i = 0, next = 0; i < n; ++i) {
    if (new_index[i] == 0) {
      new_index[i] = next++;
      hull.mesh.vertices.push_back(points[i]);
    }
  }
  for (auto& t : triangles) t = Mesh::Triangle(new_index[t[0]], new_index[t[1]], new_index[t[2]]);
  hull.mesh.triangles = std::move(triangles);
  hull.facet_of_triangle = std::move(facet_of_triangle);
  hull.planes = raw.planes;
}

ConvexHull HullOfPoints(const std::vector<Eigen::Vector3d>& points, double tol,
                        std::vector<std::vector<int>>& outlines) {
  IMAP_CHECK_ARG(points.size() >= 4,
                 fmt::format("convex hull needs >= 4 non-coplanar points, got {} points", points.size()));
  for (size_t i = 0; i < points.size(); ++i) {
    IMAP_CHECK_ARG(points[i].allFinite(), fmt::format("point {} is not finite", i));
  }
  CheckSpans3d(points, std::max(tol, 0.0));
  ConvexHull hull;
  hull.tolerance = tol;
  BuildHullMesh(RunQhull(points, tol), points, tol, hull, outlines);
  hull.volume = CalcSignedVolume(hull.mesh);
  hull.mesh_faces_on_facet.assign(hull.planes.size(), {});
  return hull;
}

// A kd-tree over points (median splits, leaves of <= 16 points) with node boxes, for
// the face map: each facet visits only the nodes its slab n·x - d >= -tol reaches.
// The points are copied into the tree (leaf ranges contiguous), so neither the build
// nor the leaf tests chase indices.
struct PointTree {
  struct Point {
    std::array<double, 3> x;  // coordinates
    int id;
  };
  struct Node {
    Eigen::Vector3d lo, hi;
    int left = -1, right = -1, first = 0, count = 0;
  };
  static constexpr int kLeafSize = 16;
  std::vector<Node> nodes;
  std::vector<Point> points;

  explicit PointTree(const std::vector<Eigen::Vector3d>& input) : points(input.size()) {
    for (size_t i = 0; i < input.size(); ++i) points[i] = {{input[i].x(), input[i].y(), input[i].z()}, static_cast<int>(i)};
    nodes.reserve(4 * input.size() / kLeafSize + 1);
    Build(0, static_cast<int>(points.size()));
  }

  int Build(int begin, int end) {
    const int id = static_cast<int>(nodes.size());
    nodes.emplace_back();
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
    for (int i = begin; i < end; ++i) {
      const Eigen::Vector3d p(points[i].x[0], points[i].x[1], points[i].x[2]);
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    nodes[id].lo = lo;
    nodes[id].hi = hi;
    if (end - begin <= kLeafSize) {
      nodes[id].first = begin;
      nodes[id].count = end - begin;
      return id;
    }
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    const int mid = begin + (end - begin) / 2;
    std::nth_element(points.begin() + begin, points.begin() + mid, points.begin() + end,
                     [axis](const Point& a, const Point& b) {
                       return a.x[axis] < b.x[axis] || (a.x[axis] == b.x[axis] && a.id < b.id);
                     });
    const int left = Build(begin, mid);
    const int right = Build(mid, end);
    nodes[id].left = left;
    nodes[id].right = right;
    return id;
  }
};

// For every point, the planes (n, d) with n·x - d >= -tol, as CSR (start, ids) with
// ascending plane ids per point. Equivalent to testing every point against every plane
// (the same expression decides at the leaves; boxes are pruned only when even their
// farthest corner is below the slab by more than a rounding margin), but a facet
// visits only the tree nodes near its plane: O(F log V + pairs) instead of O(V * F).
void FindFacetsOfPoints(const std::vector<Eigen::Vector3d>& points, const std::vector<Eigen::Vector4d>& planes,
                        double tol, std::vector<int>& start, std::vector<int>& ids) {
  const PointTree tree(points);
  const int num_points = static_cast<int>(points.size());
  const Eigen::Vector3d extent = tree.nodes[0].hi - tree.nodes[0].lo;
  const double margin = 1e-9 * (extent.norm() + tree.nodes[0].lo.cwiseAbs().maxCoeff() +
                                tree.nodes[0].hi.cwiseAbs().maxCoeff());
  std::vector<std::pair<int, int>> pairs;  // (point, plane), planes ascending
  std::vector<int> stack;
  for (int p = 0; p < static_cast<int>(planes.size()); ++p) {
    const double nx = planes[p][0], ny = planes[p][1], nz = planes[p][2], d = planes[p][3];
    const Eigen::Vector3d n(nx, ny, nz);
    stack.assign(1, 0);
    while (!stack.empty()) {
      const PointTree::Node& node = tree.nodes[stack.back()];
      stack.pop_back();
      const Eigen::Vector3d centre = 0.5 * (node.lo + node.hi), half = 0.5 * (node.hi - node.lo);
      if (n.dot(centre) + n.cwiseAbs().dot(half) - d < -tol - margin) continue;
      if (node.left >= 0) {
        stack.push_back(node.right);
        stack.push_back(node.left);
        continue;
      }
      for (int k = node.first; k < node.first + node.count; ++k) {
        const PointTree::Point& q = tree.points[k];
        if (nx * q.x[0] + ny * q.x[1] + nz * q.x[2] - d >= -tol) pairs.emplace_back(q.id, p);
      }
    }
  }
  // Counting sort by point, stable: each point's planes stay ascending.
  start.assign(num_points + 1, 0);
  for (const auto& [i, p] : pairs) ++start[i + 1];
  for (int i = 0; i < num_points; ++i) start[i + 1] += start[i];
  ids.resize(pairs.size());
  std::vector<int> cursor(start.begin(), start.end() - 1);
  for (const auto& [i, p] : pairs) ids[cursor[i]++] = p;
}

double DefaultTolerance(const std::vector<Eigen::Vector3d>& points) {
  Aabb box;
  for (const auto& p : points) box.Extend(p);
  return 1e-9 * box.diagonal();
}

}  // namespace

ConvexHull CalcConvexHull(const Mesh& mesh, double coplanar_tolerance) {
  IMAP_CHECK_ARG(!mesh.empty(), fmt::format("mesh has no triangles ({} vertices)", mesh.num_vertices()));
  IMAP_CHECK_ARG(std::isfinite(coplanar_tolerance),
                 fmt::format("coplanar_tolerance must be finite, got {}", coplanar_tolerance));
  const int nv = mesh.num_vertices();
  // Hull of the referenced vertices; `source[i]` is the mesh vertex of point i.
  std::vector<int> point_of_vertex(nv, -1);
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Mesh::Triangle& t = mesh.triangles[f];
    IMAP_CHECK_ARG((t.array() >= 0).all() && (t.array() < nv).all(),
                   fmt::format("mesh.triangles[{}] = ({}, {}, {}) indexes outside the {} vertices", f, t[0],
                               t[1], t[2], nv));
    for (int k = 0; k < 3; ++k) point_of_vertex[t[k]] = 0;
  }
  std::vector<Eigen::Vector3d> points;
  for (int v = 0; v < nv; ++v) {
    if (point_of_vertex[v] == 0) {
      point_of_vertex[v] = static_cast<int>(points.size());
      points.push_back(mesh.vertices[v]);
    }
  }
  const double tol = coplanar_tolerance >= 0.0 ? coplanar_tolerance : DefaultTolerance(points);
  std::vector<std::vector<int>> outlines;
  ConvexHull hull = HullOfPoints(points, tol, outlines);

  // Facets each point lies on (within tol), CSR over points with ascending facet ids.
  const int num_facets = static_cast<int>(hull.planes.size());
  std::vector<int> start, facets_of_point;
  FindFacetsOfPoints(points, hull.planes, tol, start, facets_of_point);
  auto lies_on = [&](int point, int facet) {
    return std::binary_search(facets_of_point.begin() + start[point], facets_of_point.begin() + start[point + 1],
                              facet);
  };
  // Per facet, its outline edges' start points and inward unit normals (in the plane),
  // computed once rather than per face tested.
  std::vector<int> edge_start(num_facets + 1, 0);
  for (int p = 0; p < num_facets; ++p) edge_start[p + 1] = edge_start[p] + static_cast<int>(outlines[p].size());
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> edges(edge_start[num_facets]);
  for (int p = 0; p < num_facets; ++p) {
    const std::vector<int>& loop = outlines[p];
    const Eigen::Vector3d n = hull.planes[p].head<3>();
    for (size_t k = 0; k < loop.size(); ++k) {
      const Eigen::Vector3d& u = points[loop[k]];
      edges[edge_start[p] + k] = {u, n.cross(points[loop[(k + 1) % loop.size()]] - u).normalized()};
    }
  }
  auto inside_outline = [&](int facet, const Eigen::Vector3d& c) {
    for (int k = edge_start[facet]; k < edge_start[facet + 1]; ++k) {
      if (edges[k].second.dot(c - edges[k].first) < -tol) return false;
    }
    return true;  // also when the outline is unknown (fallback triangulation)
  };
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Mesh::Triangle& t = mesh.triangles[f];
    const int a = point_of_vertex[t[0]], b = point_of_vertex[t[1]], c = point_of_vertex[t[2]];
    const Eigen::Vector3d normal = mesh.FaceNormal(f);
    const Eigen::Vector3d centroid = mesh.FaceCentroid(f);
    int best = -1;
    double best_dot = 0.0;
    for (int k = start[a]; k < start[a + 1]; ++k) {
      const int p = facets_of_point[k];
      const double dot = normal.dot(hull.planes[p].head<3>());
      if (dot > best_dot && lies_on(b, p) && lies_on(c, p) && inside_outline(p, centroid)) {
        best = p, best_dot = dot;
      }
    }
    if (best >= 0) hull.mesh_faces_on_facet[best].push_back(f);
  }
  return hull;
}

ConvexHull CalcConvexHull(const std::vector<Eigen::Vector3d>& points) {
  std::vector<std::vector<int>> outlines;
  return HullOfPoints(points, DefaultTolerance(points), outlines);
}

}  // namespace imap::geometry
