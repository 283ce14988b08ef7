#include "core/decomposition/iad.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <deque>
#include <string>

#include "core/common/check.h"
#include "core/decomposition/concavity.h"
#include "core/decomposition/part_util.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/plane_split.h"

namespace imap::decomposition {
namespace {

using geometry::Mesh;

void CheckOptions(const IadOptions& o) {
  IMAP_CHECK_ARG(!o.axes.empty(), "iad.axes must not be empty");
  for (std::size_t i = 0; i < o.axes.size(); ++i) {
    IMAP_CHECK_ARG(o.axes[i] >= 0 && o.axes[i] <= 2,
                   fmt::format("iad.axes[{}] must be in [0, 2], got {}", i, o.axes[i]));
    IMAP_CHECK_ARG(std::count(o.axes.begin(), o.axes.end(), o.axes[i]) == 1,
                   fmt::format("iad.axes repeats axis {}", o.axes[i]));
  }
  IMAP_CHECK_ARG(o.max_depth >= 1, fmt::format("iad.max_depth must be >= 1, got {}", o.max_depth));
  IMAP_CHECK_ARG(o.max_parts >= 1, fmt::format("iad.max_parts must be >= 1, got {}", o.max_parts));
}

struct Pending {
  Mesh mesh;
  int node;
  double volume;
};

/// Thesis alg. 12 SPLIT: the plane through the COM normal to principal axis `axis`.
bool CutThroughAxis(const Mesh& mesh, int axis, geometry::Plane& plane, geometry::PlaneSplitResult& split) {
  const geometry::MassProperties mp = geometry::CalcMassProperties(mesh);
  plane = geometry::Plane::Through(mp.center_of_mass, mp.principal_axes.col(axis));
  geometry::SplitMeshByPlane(mesh, plane, {}, split);
  return split.outcome == geometry::PlaneSplitResult::Outcome::kSplit && split.caps_complete &&
         !split.below.empty() &&
         !split.above.empty();
}

}  // namespace

DecompositionResult DecomposeInertialAxes(const Mesh& solid, const IadOptions& options, const StopToken& stop,
                                          const Progress& progress) {
  const auto start = std::chrono::steady_clock::now();
  CheckOptions(options);
  internal::CheckSolid(solid, "DecomposeInertialAxes");
  DecompositionResult result;
  result.method = Method::kInertialAxis;
  const double volume = geometry::CalcSignedVolume(solid);
  result.stats.input_volume = volume;
  const int root = internal::AddNode(result, -1, 0, volume, 0.0, solid.num_triangles());
  const bool per_axis = options.mode == IadMode::kPerAxis;
  result.num_partitions = per_axis ? static_cast<int>(options.axes.size()) : 1;
  bool limited = false;
  bool stopped = false;
  geometry::PlaneSplitResult split;
  for (int partition = 0; partition < result.num_partitions; ++partition) {
    // kPerAxis: one child node per partition under the root, holding the whole object.
    int top = root;
    if (per_axis) {
      top = internal::AddNode(result, root, partition, volume, 0.0, solid.num_triangles());
    }
    progress.Report("cutting", 0.5 * partition / result.num_partitions);
    std::deque<Pending> queue;  // breadth first: level by level
    queue.push_back({solid, top, volume});
    int parts = 1;
    while (!queue.empty()) {
      Pending p = std::move(queue.front());
      queue.pop_front();
      TreeNode& node = result.tree[p.node];
      const int depth = node.depth - (per_axis ? 1 : 0);
      const int axis = per_axis ? options.axes[partition] : 0;
      geometry::Plane plane;
      bool cut = false;
      stopped = stopped || stop.stop_requested();  // once stopped the rest become leaves, uncut
      if (!stopped && depth < options.max_depth && parts < options.max_parts) {
        cut = CutThroughAxis(p.mesh, axis, plane, split);
      } else if (!stopped && depth < options.max_depth) {
        limited = true;
      }
      if (!cut) {
        Part part;
        part.mesh = std::move(p.mesh);
        part.volume = p.volume;
        internal::AddLeaf(result, p.node, std::move(part));
        continue;
      }
      ++result.stats.cuts;
      ++parts;
      result.tree[p.node].cut = true;
      result.tree[p.node].plane = plane;
      result.tree[p.node].section_area = split.section_area;
      for (Mesh* half : {&split.below, &split.above}) {
        const double v = geometry::CalcSignedVolume(*half);
        const int child = internal::AddNode(result, p.node, partition, v, 0.0, half->num_triangles());
        queue.push_back({std::move(*half), child, v});
      }
    }
  }
  // Concavity and hull of every part, for the caller's choice of part.
  ConcavityAnalysis analysis;
  ConcavityOptions concavity_options;
  concavity_options.stop = stop;
  std::string error;
  for (Part& part : result.parts) {
    if (progress.due()) {
      const auto i = static_cast<double>(&part - result.parts.data());
      progress.Report("analysing", 0.5 + 0.5 * i / static_cast<double>(result.parts.size()),
                      fmt::format("concavity of part {} of {}", i + 1, result.parts.size()));
    }
    stopped = stopped || stop.stop_requested();
    if (stopped) continue;
    if (!TryAnalyzeConcavity(part.mesh, concavity_options, analysis, &error)) {
      IMAP_CHECK_ARG(stop.stop_requested(), error);  // as AnalyzeConcavity would throw
      stopped = true;
      continue;
    }
    ++result.stats.hulls;
    part.hull_volume = analysis.hull.volume;
    part.concavity = analysis.concavity;
    result.tree[part.node].concavity = part.concavity;
    result.stats.max_concavity = std::max(result.stats.max_concavity, part.concavity);
  }
  result.stop_reason = stopped ? StopReason::kStopped : limited ? StopReason::kMaxParts : StopReason::kConverged;
  result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace imap::decomposition
