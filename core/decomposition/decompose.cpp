#include <fmt/format.h>

#include <chrono>

#include "core/common/check.h"
#include "core/decomposition/acd.h"
#include "core/decomposition/decomposition.h"
#include "core/decomposition/exact.h"
#include "core/decomposition/iad.h"
#include "core/geometry/validation.h"

namespace imap::decomposition {

const char* StopReasonName(StopReason reason) {
  switch (reason) {
    case StopReason::kConverged: return "converged";
    case StopReason::kMaxParts: return "max_parts";
    case StopReason::kNoValidCut: return "no_valid_cut";
    case StopReason::kMinPartVolume: return "min_part_volume";
    case StopReason::kStopped: return "stopped";
  }
  return "unknown";
}

const char* MethodName(Method method) {
  switch (method) {
    case Method::kInertialAxis: return "iad";
    case Method::kApproximateConvex: return "acd";
    case Method::kExact: return "exact";
  }
  return "unknown";
}

DecompositionResult Decompose(const geometry::Mesh& mesh, const DecompositionOptions& options,
                              const StopToken& stop) {
  const auto start = std::chrono::steady_clock::now();
  IMAP_CHECK_ARG(!mesh.empty(), fmt::format("Decompose: mesh has no triangles ({} vertices)", mesh.num_vertices()));
  const geometry::MeshReport report = geometry::ValidateMesh(mesh);
  IMAP_CHECK_ARG(report.invalid_faces == 0,
                 fmt::format("Decompose: {} triangles index outside the {} vertices", report.invalid_faces,
                             mesh.num_vertices()));
  IMAP_CHECK_ARG(report.non_finite_vertices == 0,
                 fmt::format("Decompose: {} vertices are not finite", report.non_finite_vertices));
  if (options.method == Method::kExact) {  // refuse before any repair work
    IMAP_CHECK_ARG(mesh.num_triangles() <= options.exact.max_triangles,
                   fmt::format("exact decomposition refused: the mesh has {} triangles, more than "
                               "exact.max_triangles = {}; use method acd or iad, or simplify the mesh",
                               mesh.num_triangles(), options.exact.max_triangles));
  }
  std::optional<geometry::RepairReport> repair;
  geometry::Mesh repaired;
  const geometry::Mesh* solid = &mesh;
  if (!report.IsSolid()) {
    IMAP_CHECK_ARG(options.repair, fmt::format("Decompose: mesh is not a closed outward solid ({}) and "
                                               "options.repair is false",
                                               geometry::SummarizeMeshReport(report)));
    repaired = mesh;
    options.progress.Report("repairing", 0.0, "repairing the input into a closed solid");
    repair = geometry::RepairMesh(repaired, options.repair_options, stop);
    if (repair->stopped) {
      DecompositionResult stopped;
      stopped.method = options.method;
      stopped.stop_reason = StopReason::kStopped;
      stopped.repair = std::move(repair);
      stopped.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      return stopped;
    }
    IMAP_CHECK_ARG(repair->after.IsSolid() && !repaired.empty(),
                   fmt::format("Decompose: mesh is not a closed outward solid and could not be repaired into "
                               "one; before: {}; after repair: {}",
                               geometry::SummarizeMeshReport(repair->before),
                               geometry::SummarizeMeshReport(repair->after)));
    solid = &repaired;
  }
  DecompositionResult result;
  switch (options.method) {
    case Method::kInertialAxis: result = DecomposeInertialAxes(*solid, options.iad, stop, options.progress); break;
    case Method::kApproximateConvex:
      result = internal::DecomposeApproximateConvexOfSolid(*solid, options.acd, stop, options.progress);
      break;
    case Method::kExact:
      options.progress.Report("exact", 0.0, "exact convex decomposition (CGAL)");
      result = DecomposeExact(*solid, options.exact);
      break;
  }
  result.repair = std::move(repair);
  result.stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace imap::decomposition
