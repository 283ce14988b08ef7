#include "core/decomposition/acd.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <string>

#include "core/common/check.h"
#include "core/decomposition/concavity.h"
#include "core/decomposition/cutting_plane.h"
#include "core/decomposition/part_util.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/plane_split.h"

namespace imap::decomposition {
namespace {

using geometry::Mesh;

constexpr int kMaxNotchTries = 8;  ///< notches tried per part before giving up on it

void CheckOptions(const AcdOptions& o) {
  IMAP_CHECK_ARG(std::isfinite(o.lambda) && o.lambda > 0.0,
                 fmt::format("acd.lambda must be finite and > 0, got {}", o.lambda));
  IMAP_CHECK_ARG(o.max_parts >= 1, fmt::format("acd.max_parts must be >= 1, got {}", o.max_parts));
  IMAP_CHECK_ARG(std::isfinite(o.min_part_volume) && o.min_part_volume >= 0.0,
                 fmt::format("acd.min_part_volume must be finite and >= 0, got {}", o.min_part_volume));
  IMAP_CHECK_ARG(o.fan_steps >= 0 && o.fan_steps <= 32,
                 fmt::format("acd.fan_steps must be in [0, 32], got {}", o.fan_steps));
  IMAP_CHECK_ARG(o.notch_min_angle >= 0.0 && o.notch_min_angle < M_PI,
                 fmt::format("acd.notch_min_angle must be in [0, pi), got {}", o.notch_min_angle));
  IMAP_CHECK_ARG(std::isfinite(o.hull_tolerance) && o.hull_tolerance > 0.0,
                 fmt::format("acd.hull_tolerance must be finite and > 0, got {}", o.hull_tolerance));
}

/// A part waiting to be cut (or to become a leaf).
struct Item {
  Mesh mesh;
  int node = -1;
  double volume = 0.0;
  ConcavityAnalysis analysis;
};

enum class CutOutcome { kCut, kNoValidCut, kTooSmall, kStopped };

/// What one accepted cut produced.
struct Cut {
  geometry::Plane plane;
  double section_area = 0.0;
  int notch = -1;
  std::vector<Mesh> pieces;
  std::vector<double> volumes;
  std::vector<ConcavityAnalysis> analyses;  ///< of each piece, reused as its Item's
};

/// Concavity options for a part: the hull tolerance stays `hull_tol_abs` metres for
/// every part (AnalyzeConcavity takes it relative to the part's own bbox diagonal).
ConcavityOptions PartConcavityOptions(const Mesh& part, double hull_tol_abs, double notch_min_angle,
                                      const StopToken& stop) {
  ConcavityOptions o;
  o.hull_tolerance = hull_tol_abs / std::max(part.CalcBoundingBox().diagonal(), 1e-300);
  o.notch_min_angle = notch_min_angle;
  o.stop = stop;
  return o;
}

/// Thesis alg. 13 body + alg. 14: cut `item` at its deepest notches, smallest section first.
/// Each accepted piece is analysed here (the analysis also checks that it is a
/// 2-manifold, which the next stage needs), so it is not analysed twice.
CutOutcome TryCut(const Item& item, const AcdOptions& options, double lambda, double min_volume,
                  double hull_tol_abs, const StopToken& stop, DecompositionStats& stats,
                  geometry::PlaneSplitResult& split, Cut& cut) {
  const ConcavityAnalysis& a = item.analysis;
  bool too_small = false;
  std::vector<Mesh> below_pieces, above_pieces;
  const int tries = std::min<int>(kMaxNotchTries, static_cast<int>(a.order.size()));
  for (int t = 0; t < tries; ++t) {
    const Notch& notch = a.notches[a.order[t]];
    if (notch.concavity <= lambda) break;
    if (stop.stop_requested()) return CutOutcome::kStopped;
    const std::vector<CuttingPlane> planes = CalcNotchCuttingPlanes(item.mesh, notch, options.fan_steps);
    stats.candidate_planes += static_cast<int>(planes.size());
    const Eigen::Vector3d mid = 0.5 * (item.mesh.vertices[notch.v0] + item.mesh.vertices[notch.v1]);
    geometry::PlaneSplitOptions split_options;
    split_options.only_loop_through = mid;
    split_options.cut_until_separated = true;
    for (const CuttingPlane& candidate : planes) {
      if (!(candidate.section_area > 0.0)) continue;  // touches the part only along the notch
      if (stop.stop_requested()) return CutOutcome::kStopped;
      geometry::SplitMeshByPlane(item.mesh, candidate.plane, split_options, split);
      if (split.outcome != geometry::PlaneSplitResult::Outcome::kSplit || !split.caps_complete ||
          split.below.empty() || split.above.empty()) {
        ++stats.rejected_cuts;
        continue;
      }
      internal::SplitComponents(split.below, below_pieces);
      internal::SplitComponents(split.above, above_pieces);
      cut.pieces.clear();
      cut.volumes.clear();
      bool ok = true;
      for (auto* list : {&below_pieces, &above_pieces}) {
        for (Mesh& piece : *list) {
          const double v = geometry::CalcSignedVolume(piece);
          if (!(v > min_volume)) {
            too_small = true;
            ok = false;
          }
          cut.volumes.push_back(v);
          cut.pieces.push_back(std::move(piece));
        }
      }
      if (cut.analyses.size() < cut.pieces.size()) cut.analyses.resize(cut.pieces.size());
      for (std::size_t i = 0; ok && i < cut.pieces.size(); ++i) {
        if (stop.stop_requested()) return CutOutcome::kStopped;
        const ConcavityOptions o = PartConcavityOptions(cut.pieces[i], hull_tol_abs, options.notch_min_angle, stop);
        ok = TryAnalyzeConcavity(cut.pieces[i], o, cut.analyses[i]);
        if (!ok && stop.stop_requested()) return CutOutcome::kStopped;
        if (ok) ++stats.hulls;
      }
      if (!ok) {
        ++stats.rejected_cuts;
        continue;
      }
      cut.plane = candidate.plane;
      cut.section_area = split.section_area;
      cut.notch = a.order[t];
      return CutOutcome::kCut;
    }
  }
  return too_small ? CutOutcome::kTooSmall : CutOutcome::kNoValidCut;
}

}  // namespace

DecompositionResult DecomposeApproximateConvex(const Mesh& solid, const AcdOptions& options, const StopToken& stop) {
  CheckOptions(options);
  internal::CheckSolid(solid, "DecomposeApproximateConvex");
  return internal::DecomposeApproximateConvexOfSolid(solid, options, stop);
}

DecompositionResult internal::DecomposeApproximateConvexOfSolid(const Mesh& solid, const AcdOptions& options,
                                                                const StopToken& stop, const Progress& progress) {
  const auto start = std::chrono::steady_clock::now();
  CheckOptions(options);
  DecompositionResult result;
  result.method = Method::kApproximateConvex;
  const double volume = geometry::CalcSignedVolume(solid);
  const double diag = solid.CalcBoundingBox().diagonal();
  const double lambda = options.lambda_mode == LambdaMode::kRelative ? options.lambda * diag : options.lambda;
  const double min_volume = options.relative_min_volume ? options.min_part_volume * volume : options.min_part_volume;
  result.stats.input_volume = volume;
  result.stats.lambda = lambda;
  const double hull_tol_abs = options.hull_tolerance * diag;

  const int root = internal::AddNode(result, -1, 0, volume, 0.0, solid.num_triangles());
  std::vector<Item> pending;
  bool unanalysed = false;  // a piece was left unanalysed because `stop` fired
  // `analysis`: the piece's, when TryCut made it; else it is analysed here (not once stopped:
  // the piece then keeps an empty analysis, concavity 0).
  auto push = [&](Mesh mesh, int parent, double v, ConcavityAnalysis* analysis) {
    Item item;
    item.mesh = std::move(mesh);
    item.volume = v;
    if (analysis != nullptr) {
      item.analysis = std::move(*analysis);
    } else if (std::string error; TryAnalyzeConcavity(
                   item.mesh, PartConcavityOptions(item.mesh, hull_tol_abs, options.notch_min_angle, stop),
                   item.analysis, &error)) {
      ++result.stats.hulls;
    } else {
      IMAP_CHECK_ARG(stop.stop_requested(), error);  // the solid check makes any other failure a bug
      item.analysis = ConcavityAnalysis{};
      unanalysed = true;
    }
    item.node = parent < 0 ? root : internal::AddNode(result, parent, 0, v, item.analysis.concavity,
                                                      item.mesh.num_triangles());
    if (parent < 0) result.tree[root].concavity = item.analysis.concavity;
    pending.push_back(std::move(item));
  };
  progress.Report("analysing", 0.0, "concavity of the input");
  {
    std::vector<Mesh> components;
    if (internal::SplitComponents(solid, components) == 1) {
      push(std::move(components[0]), -1, volume, nullptr);
    } else {
      for (Mesh& c : components) {
        const double v = geometry::CalcSignedVolume(c);
        push(std::move(c), root, v, nullptr);
      }
    }
  }
  auto make_leaf = [&](Item& item) {
    Part part;
    part.volume = item.volume;
    part.hull_volume = item.analysis.hull.volume;
    part.concavity = item.analysis.concavity;
    part.mesh = std::move(item.mesh);
    result.stats.max_concavity = std::max(result.stats.max_concavity, part.concavity);
    internal::AddLeaf(result, item.node, std::move(part));
  };

  StopReason reason = StopReason::kConverged;
  geometry::PlaneSplitResult split;
  Cut cut;
  while (!pending.empty()) {
    if (stop.stop_requested()) {
      reason = StopReason::kStopped;
      break;
    }
    // The part of largest concavity (ties: the earliest node).
    std::size_t worst = 0;
    for (std::size_t i = 1; i < pending.size(); ++i) {
      if (pending[i].analysis.concavity > pending[worst].analysis.concavity) worst = i;
    }
    const double concavity = pending[worst].analysis.concavity;
    const std::size_t parts = result.parts.size() + pending.size();
    if (progress.due()) {
      progress.Report("cutting",
                      std::max(static_cast<double>(parts) / options.max_parts, concavity > 0.0 ? lambda / concavity : 1.0),
                      fmt::format("{} cuts, {} parts, largest concavity {:.3g} m (lambda {:.3g} m)", result.stats.cuts,
                                  parts, concavity, lambda));
    }
    if (concavity <= lambda) break;
    if (static_cast<int>(parts) >= options.max_parts) {
      reason = StopReason::kMaxParts;
      break;
    }
    Item item = std::move(pending[worst]);
    pending.erase(pending.begin() + static_cast<std::ptrdiff_t>(worst));
    const CutOutcome outcome =
        TryCut(item, options, lambda, min_volume, hull_tol_abs, stop, result.stats, split, cut);
    if (outcome == CutOutcome::kStopped) {
      reason = StopReason::kStopped;
      make_leaf(item);
      break;
    }
    if (outcome != CutOutcome::kCut) {
      if (reason == StopReason::kConverged) {
        reason = outcome == CutOutcome::kTooSmall ? StopReason::kMinPartVolume : StopReason::kNoValidCut;
      }
      make_leaf(item);
      continue;
    }
    ++result.stats.cuts;
    TreeNode& node = result.tree[item.node];
    node.cut = true;
    node.plane = cut.plane;
    node.section_area = cut.section_area;
    const Notch& notch = item.analysis.notches[cut.notch];
    node.notch = std::make_pair(item.mesh.vertices[notch.v0], item.mesh.vertices[notch.v1]);
    node.notch_concavity = notch.concavity;
    for (std::size_t i = 0; i < cut.pieces.size(); ++i) {
      push(std::move(cut.pieces[i]), item.node, cut.volumes[i], &cut.analyses[i]);
    }
  }
  if (unanalysed) reason = StopReason::kStopped;
  for (Item& item : pending) make_leaf(item);
  // Leaves in tree order, so the part order does not depend on the cutting order.
  std::sort(result.parts.begin(), result.parts.end(), [](const Part& x, const Part& y) { return x.node < y.node; });
  for (std::size_t i = 0; i < result.parts.size(); ++i) result.tree[result.parts[i].node].part = static_cast<int>(i);
  result.stop_reason = reason;
  result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace imap::decomposition
