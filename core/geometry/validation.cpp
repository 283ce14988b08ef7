#include "core/geometry/validation.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>

namespace imap::geometry {
namespace {

/// Relative area below which a face counts as degenerate (times bbox diagonal squared);
/// the same threshold as shared/tools/meshcheck.py.
constexpr double kDegenerateAreaRel = 1e-12;

/// Union-find with path halving and union by index (smaller root wins, so the result does
/// not depend on the order of unions: deterministic labels).
class DisjointSets {
 public:
  explicit DisjointSets(int n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }
  int Find(int x) {
    while (parent_[x] != x) {
      parent_[x] = parent_[parent_[x]];
      x = parent_[x];
    }
    return x;
  }
  void Unite(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return;
    if (a < b) std::swap(a, b);
    parent_[a] = b;
  }

 private:
  std::vector<int> parent_;
};

/// One directed use of an undirected edge {lo, hi} by a triangle.
struct HalfEdge {
  std::uint64_t key;   ///< lo << 32 | hi
  int face;            ///< index into the valid-face list
  int corner_lo;       ///< corner id 3 * face + k of vertex lo in that face
  int corner_hi;       ///< corner id of vertex hi
  bool forward;        ///< traversed lo -> hi
};

std::string Count(long n, std::string_view singular, std::string_view plural) {
  return fmt::format("{} {}", n, n == 1 ? singular : plural);
}

}  // namespace

MeshReport ValidateMesh(const Mesh& mesh) {
  MeshReport r;
  r.num_vertices = mesh.num_vertices();
  r.num_triangles = mesh.num_triangles();
  const int nv = r.num_vertices;

  std::vector<char> finite(nv);
  for (int v = 0; v < nv; ++v) {
    finite[v] = mesh.vertices[v].allFinite() ? 1 : 0;
    r.non_finite_vertices += finite[v] ? 0 : 1;
  }

  // Valid faces: all indices in range. The others are counted and left out of everything.
  std::vector<Mesh::Triangle> faces;
  faces.reserve(mesh.triangles.size());
  for (const Mesh::Triangle& t : mesh.triangles) {
    if ((t.array() >= 0).all() && (t.array() < nv).all()) {
      faces.push_back(t);
    } else {
      ++r.invalid_faces;
    }
  }
  const int nf = static_cast<int>(faces.size());

  std::vector<char> referenced(nv, 0);
  for (const auto& t : faces) {
    for (int k = 0; k < 3; ++k) referenced[t[k]] = 1;
  }
  int nv_ref = 0;
  for (int v = 0; v < nv; ++v) {
    if (!referenced[v]) continue;
    ++nv_ref;
    if (finite[v]) r.bbox.Extend(mesh.vertices[v]);
  }
  r.unreferenced_vertices = nv - nv_ref;
  const double diag = r.bbox.diagonal();
  const double area_tol = kDegenerateAreaRel * diag * diag;

  // Degenerate and duplicate faces. A face that repeats an index is collapsed to an edge or
  // a point: it is counted as degenerate and left out of the topology below (otherwise the
  // sliver left by welding two corners would turn its edge into a non-manifold one).
  std::vector<char> collapsed(nf, 0);
  std::vector<std::array<int, 3>> sorted_faces(nf);
  for (int f = 0; f < nf; ++f) {
    const auto& t = faces[f];
    std::array<int, 3> s = {t[0], t[1], t[2]};
    std::sort(s.begin(), s.end());
    sorted_faces[f] = s;
    const bool repeated = s[0] == s[1] || s[1] == s[2];
    collapsed[f] = repeated ? 1 : 0;
    bool tiny = false;
    if (!repeated && finite[t[0]] && finite[t[1]] && finite[t[2]]) {
      const Eigen::Vector3d& a = mesh.vertices[t[0]];
      tiny = 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm() <= area_tol;
    }
    if (repeated || tiny) ++r.degenerate_faces;
  }
  // Duplicates among the proper (non-collapsed) faces.
  sorted_faces.erase(std::remove_if(sorted_faces.begin(), sorted_faces.end(),
                                    [](const std::array<int, 3>& t) { return t[0] == t[1] || t[1] == t[2]; }),
                     sorted_faces.end());
  std::sort(sorted_faces.begin(), sorted_faces.end());
  for (std::size_t f = 1; f < sorted_faces.size(); ++f) {
    if (sorted_faces[f] == sorted_faces[f - 1]) ++r.duplicate_faces;
  }

  // Half-edges sorted by undirected edge: every edge is one run of equal keys.
  std::vector<HalfEdge> half_edges;
  half_edges.reserve(3 * static_cast<std::size_t>(nf));
  int nf_topo = 0;
  for (int f = 0; f < nf; ++f) {
    if (collapsed[f]) continue;
    ++nf_topo;
    for (int k = 0; k < 3; ++k) {
      const int a = faces[f][k];
      const int b = faces[f][(k + 1) % 3];
      const int ca = 3 * f + k;
      const int cb = 3 * f + (k + 1) % 3;
      const bool forward = a < b;
      const auto lo = static_cast<std::uint64_t>(forward ? a : b);
      const auto hi = static_cast<std::uint64_t>(forward ? b : a);
      half_edges.push_back({lo << 32 | hi, f, forward ? ca : cb, forward ? cb : ca, forward});
    }
  }
  std::sort(half_edges.begin(), half_edges.end(), [](const HalfEdge& x, const HalfEdge& y) {
    return x.key != y.key ? x.key < y.key : x.face < y.face;
  });

  DisjointSets face_sets(nf);
  DisjointSets corner_sets(3 * nf);
  std::vector<std::size_t> edge_first;  // index of the first half-edge of every edge
  edge_first.reserve(half_edges.size() / 2 + 1);
  for (std::size_t i = 0; i < half_edges.size();) {
    std::size_t j = i + 1;
    while (j < half_edges.size() && half_edges[j].key == half_edges[i].key) ++j;
    const std::size_t uses = j - i;
    edge_first.push_back(i);
    if (uses == 1) {
      ++r.boundary_edges;
    } else if (uses > 2) {
      ++r.non_manifold_edges;
    } else if (half_edges[i].forward == half_edges[i + 1].forward) {
      ++r.inconsistent_edges;
    }
    for (std::size_t k = i + 1; k < j; ++k) {
      face_sets.Unite(half_edges[i].face, half_edges[k].face);
      corner_sets.Unite(half_edges[i].corner_lo, half_edges[k].corner_lo);
      corner_sets.Unite(half_edges[i].corner_hi, half_edges[k].corner_hi);
    }
    i = j;
  }
  r.num_edges = static_cast<int>(edge_first.size());
  r.closed = nf_topo > 0 && r.boundary_edges == 0 && r.non_manifold_edges == 0;
  r.oriented = nf_topo > 0 && r.inconsistent_edges == 0 && r.non_manifold_edges == 0;

  {
    std::vector<char> used(nv, 0);
    int nv_topo = 0;
    for (int f = 0; f < nf; ++f) {
      if (collapsed[f]) continue;
      for (int k = 0; k < 3; ++k) {
        if (!used[faces[f][k]]) {
          used[faces[f][k]] = 1;
          ++nv_topo;
        }
      }
    }
    r.euler_characteristic = nv_topo - r.num_edges + nf_topo;
  }

  // Pinch vertices: corners of one vertex that fall in more than one fan.
  {
    std::vector<int> fan(nv, -1);
    std::vector<char> pinched(nv, 0);
    for (int c = 0; c < 3 * nf; ++c) {
      if (collapsed[c / 3]) continue;
      const int v = faces[c / 3][c % 3];
      const int root = corner_sets.Find(c);
      if (fan[v] < 0) {
        fan[v] = root;
      } else if (fan[v] != root && !pinched[v]) {
        pinched[v] = 1;
        ++r.non_manifold_vertices;
      }
    }
  }

  // Components, numbered in order of their first face.
  std::vector<int> comp(nf, -1);
  {
    std::vector<int> id_of_root(nf, -1);
    for (int f = 0; f < nf; ++f) {
      if (collapsed[f]) continue;
      const int root = face_sets.Find(f);
      if (id_of_root[root] < 0) id_of_root[root] = r.components++;
      comp[f] = id_of_root[root];
    }
  }

  // Signed volume about the bbox centre (smaller round-off than about the origin; the sum
  // is origin-independent for closed meshes).
  r.component_volumes.assign(r.components, 0.0);
  const Eigen::Vector3d o = r.bbox.empty() ? Eigen::Vector3d::Zero() : r.bbox.center();
  for (int f = 0; f < nf; ++f) {
    const auto& t = faces[f];
    if (collapsed[f] || !(finite[t[0]] && finite[t[1]] && finite[t[2]])) continue;
    const Eigen::Vector3d a = mesh.vertices[t[0]] - o;
    const Eigen::Vector3d b = mesh.vertices[t[1]] - o;
    const Eigen::Vector3d c = mesh.vertices[t[2]] - o;
    r.component_volumes[comp[f]] += a.dot(b.cross(c)) / 6.0;
  }
  r.signed_volume = std::accumulate(r.component_volumes.begin(), r.component_volumes.end(), 0.0);
  r.outward = r.closed && r.oriented && r.signed_volume > 0.0;

  // Genus per component, g_c = (2 - chi_c) / 2, for closed orientable manifolds. Without
  // pinch vertices every vertex lies in exactly one component.
  if (r.closed && r.oriented && r.non_manifold_vertices == 0) {
    std::vector<long> chi(r.components, 0);
    std::vector<int> vertex_comp(nv, -1);
    for (int f = 0; f < nf; ++f) {
      if (collapsed[f]) continue;
      chi[comp[f]] += 1;  // F
      for (int k = 0; k < 3; ++k) vertex_comp[faces[f][k]] = comp[f];
    }
    for (int v = 0; v < nv; ++v) {
      if (vertex_comp[v] >= 0) chi[vertex_comp[v]] += 1;  // V
    }
    for (const std::size_t i : edge_first) chi[comp[half_edges[i].face]] -= 1;  // E
    bool even = true;
    for (const long c : chi) even = even && (c % 2 == 0);
    if (even) {
      int total = 0;
      for (const long c : chi) {
        r.component_genus.push_back(static_cast<int>((2 - c) / 2));
        total += r.component_genus.back();
      }
      r.genus = total;
    }
  }

  // Issues, most serious first.
  auto& issues = r.issues;
  if (r.num_triangles == 0) issues.push_back("mesh has no triangles");
  if (r.invalid_faces > 0) {
    issues.push_back(fmt::format("{} with a vertex index outside [0, {}) (ignored)",
                                 Count(r.invalid_faces, "triangle", "triangles"), nv));
  }
  if (r.non_finite_vertices > 0) {
    issues.push_back(fmt::format("{} with a non-finite coordinate",
                                 Count(r.non_finite_vertices, "vertex", "vertices")));
  }
  if (r.boundary_edges > 0) {
    issues.push_back(fmt::format("{}: mesh is not closed",
                                 Count(r.boundary_edges, "boundary edge", "boundary edges")));
  }
  if (r.non_manifold_edges > 0) {
    issues.push_back(fmt::format("{} (shared by more than two faces)",
                                 Count(r.non_manifold_edges, "non-manifold edge", "non-manifold edges")));
  }
  if (r.non_manifold_vertices > 0) {
    issues.push_back(fmt::format("{} (separate face fans meet at one vertex)",
                                 Count(r.non_manifold_vertices, "non-manifold vertex",
                                       "non-manifold vertices")));
  }
  if (r.inconsistent_edges > 0) {
    issues.push_back(fmt::format("orientation is inconsistent across {}",
                                 Count(r.inconsistent_edges, "edge", "edges")));
  }
  if (r.closed && r.oriented && r.signed_volume < 0.0) {
    issues.push_back(fmt::format("mesh is inside-out (negative volume {:.6g})", r.signed_volume));
  } else if (r.closed && r.oriented && r.signed_volume == 0.0) {
    issues.push_back("mesh encloses zero volume");
  }
  if (r.closed && r.oriented && r.components > 1) {
    const long negative = std::count_if(r.component_volumes.begin(), r.component_volumes.end(),
                                        [](double v) { return v < 0.0; });
    if (negative > 0 && r.signed_volume > 0.0) {
      issues.push_back(fmt::format("{} of {} components have negative volume (inside-out parts or cavities)",
                                   negative, r.components));
    }
  }
  if (r.degenerate_faces > 0) {
    issues.push_back(fmt::format("{} (zero area or repeated vertex index)",
                                 Count(r.degenerate_faces, "degenerate face", "degenerate faces")));
  }
  if (r.duplicate_faces > 0) {
    issues.push_back(fmt::format("{} (same vertices as another face)",
                                 Count(r.duplicate_faces, "duplicate face", "duplicate faces")));
  }
  if (r.unreferenced_vertices > 0) {
    issues.push_back(fmt::format("{} not used by any triangle",
                                 Count(r.unreferenced_vertices, "vertex", "vertices")));
  }
  return r;
}

std::string SummarizeMeshReport(const MeshReport& r) {
  std::string s = fmt::format(
      "V={} F={} E={} boundary={} non-manifold edges={} vertices={} inconsistent={} "
      "degenerate={} duplicate={} components={} chi={} closed={} oriented={} outward={} "
      "volume={:.6g}",
      r.num_vertices, r.num_triangles, r.num_edges, r.boundary_edges, r.non_manifold_edges,
      r.non_manifold_vertices, r.inconsistent_edges, r.degenerate_faces, r.duplicate_faces,
      r.components, r.euler_characteristic, r.closed, r.oriented, r.outward, r.signed_volume);
  if (r.genus) s += fmt::format(" genus={}", *r.genus);
  return s;
}

}  // namespace imap::geometry
