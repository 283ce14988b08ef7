#include "core/decomposition/part_util.h"

#include <fmt/format.h>

#include <numeric>

#include "core/common/check.h"
#include "core/geometry/validation.h"

namespace imap::decomposition::internal {
namespace {

int Find(std::vector<int>& parent, int i) {
  while (parent[i] != i) i = parent[i] = parent[parent[i]];
  return i;
}

}  // namespace

int SplitComponents(const geometry::Mesh& mesh, std::vector<geometry::Mesh>& components) {
  const int nv = mesh.num_vertices();
  thread_local std::vector<int> parent, comp_of_root, remap;
  parent.resize(nv);
  std::iota(parent.begin(), parent.end(), 0);
  for (const auto& t : mesh.triangles) {
    const int r = Find(parent, t[0]);
    parent[Find(parent, t[1])] = r;
    parent[Find(parent, t[2])] = r;
  }
  comp_of_root.assign(nv, -1);
  int count = 0;
  for (const auto& t : mesh.triangles) {
    const int r = Find(parent, t[0]);
    if (comp_of_root[r] < 0) comp_of_root[r] = count++;
  }
  components.assign(count, geometry::Mesh{});
  if (count == 1) {
    // Common case: one piece; drop unused vertices only.
    remap.assign(nv, -1);
    geometry::Mesh& out = components[0];
    for (const auto& t : mesh.triangles) {
      geometry::Mesh::Triangle m;
      for (int k = 0; k < 3; ++k) {
        if (remap[t[k]] < 0) {
          remap[t[k]] = out.num_vertices();
          out.vertices.push_back(mesh.vertices[t[k]]);
        }
        m[k] = remap[t[k]];
      }
      out.triangles.push_back(m);
    }
    return 1;
  }
  remap.assign(nv, -1);
  for (const auto& t : mesh.triangles) {
    geometry::Mesh& out = components[comp_of_root[Find(parent, t[0])]];
    geometry::Mesh::Triangle m;
    for (int k = 0; k < 3; ++k) {
      if (remap[t[k]] < 0) {
        remap[t[k]] = out.num_vertices();
        out.vertices.push_back(mesh.vertices[t[k]]);
      }
      m[k] = remap[t[k]];
    }
    out.triangles.push_back(m);
  }
  return count;
}

void CheckSolid(const geometry::Mesh& mesh, const char* who) {
  IMAP_CHECK_ARG(!mesh.empty(), fmt::format("{}: mesh has no triangles", who));
  const geometry::MeshReport report = geometry::ValidateMesh(mesh);
  IMAP_CHECK_ARG(report.IsSolid() && report.invalid_faces == 0 && report.non_finite_vertices == 0,
                 fmt::format("{}: mesh is not a closed outward solid ({}); repair it first (Decompose does "
                             "with options.repair)",
                             who, geometry::SummarizeMeshReport(report)));
}

int AddNode(DecompositionResult& result, int parent, int partition, double volume, double concavity,
            int num_triangles) {
  TreeNode node;
  node.parent = parent;
  node.partition = partition;
  node.depth = parent >= 0 ? result.tree[parent].depth + 1 : 0;
  node.volume = volume;
  node.concavity = concavity;
  node.num_triangles = num_triangles;
  const int id = static_cast<int>(result.tree.size());
  result.tree.push_back(std::move(node));
  if (parent >= 0) result.tree[parent].children.push_back(id);
  return id;
}

void AddLeaf(DecompositionResult& result, int node, Part part) {
  part.node = node;
  part.partition = result.tree[node].partition;
  part.num_triangles = part.mesh.num_triangles();
  result.tree[node].part = static_cast<int>(result.parts.size());
  result.parts.push_back(std::move(part));
}

}  // namespace imap::decomposition::internal
