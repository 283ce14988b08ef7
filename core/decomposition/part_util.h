#pragma once
/// @file
/// Internal helpers shared by the decomposition methods (not part of the API the
/// server uses): connected components, part records, tree bookkeeping.

#include <vector>

#include "core/decomposition/decomposition.h"
#include "core/geometry/mesh.h"

namespace imap::decomposition::internal {

/// Splits `mesh` into its vertex-connected components, each compacted to the
/// vertices it uses (order kept), in order of their lowest triangle. Returns the count.
int SplitComponents(const geometry::Mesh& mesh, std::vector<geometry::Mesh>& components);

/// Throws InvalidArgument unless `mesh` is a closed, outward solid (ValidateMesh),
/// naming `who` and what is wrong.
void CheckSolid(const geometry::Mesh& mesh, const char* who);

/// Appends a tree node for `mesh` under `parent` (-1: root) and returns its index.
int AddNode(DecompositionResult& result, int parent, int partition, double volume, double concavity,
            int num_triangles);

/// Makes node `node` a leaf holding `part` (fills part.node/partition, pushes it).
void AddLeaf(DecompositionResult& result, int node, Part part);

}  // namespace imap::decomposition::internal
