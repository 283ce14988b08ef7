// Decompose {"object": <object spec>, "method": "acd"|"iad"|"exact", ...options,
//            "output": "inline"|"summary", "export": {"format": "obj"|"stl"|"ply"|"glb", "single_file": bool}}:
// object decomposition of thesis chapter 4 (core/decomposition/decomposition.h). Parts are in
// the world frame; inline meshes as vertex/triangle arrays, exports as base64 files (one per
// part, or one GLB holding every part as its own node) — the server never writes files for a request.
// Wire types: protocol/types/decompose.h.
#include <fmt/format.h>

#include <chrono>

#include "core/decomposition/decomposition.h"
#include "core/decomposition/parts_glb.h"
#include "core/geometry/mesh_io.h"
#include "protocol/types/decompose.h"
#include "server/handlers/decomposition_json.h"
#include "server/handlers/object_resolver.h"
#include "server/request_context.h"
#include "server/rpc_error.h"

namespace imap::server::handlers {

namespace {
using nlohmann::json;
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }

// The exported files of `r` (parts in O, posed into W by X_WO) in `format` (its name as the
// request gave it: the file names end in it).
std::vector<protocol::DecomposeResult::File> ExportFiles(const decomposition::DecompositionResult& r,
                                                         const Eigen::Isometry3d& X_WO,
                                                         const protocol::DecomposeRequest::Export& ex) {
  std::vector<protocol::DecomposeResult::File> files;
  if (ex.single_file.value_or(false)) {
    decomposition::DecompositionResult posed = r;  // parts in W, like every other output
    for (decomposition::Part& p : posed.parts) p.mesh = geometry::Transformed(std::move(p.mesh), X_WO);
    files.push_back({"parts.glb", std::nullopt, static_cast<int64_t>(posed.parts.size()),
                     decomposition::ExportPartsGlbToMemory(posed)});
    return files;
  }
  // The decoder admitted only obj, stl, ply and glb (ASCII case ignored).
  const geometry::MeshFormat format = *geometry::MeshFormatFromExtension("part." + ex.format);
  for (std::size_t i = 0; i < r.parts.size(); ++i) {
    const geometry::Mesh part_W = geometry::Transformed(r.parts[i].mesh, X_WO);
    files.push_back({fmt::format("part_{}.{}", i, ex.format), static_cast<int64_t>(i), std::nullopt,
                     geometry::SaveMeshToMemory(part_W, format)});
  }
  return files;
}
}  // namespace

json HandleDecompose(RequestContext& ctx) {
  const auto t0 = Clock::now();
  const protocol::DecomposeRequest request = protocol::DecodeDecomposeRequest(ctx.params);
  decomposition::DecompositionOptions options = ToCore(request.options);
  const ResolvedObject object = ResolveObject(request.object, ctx.server, "params.object", &ctx.stop);
  options.progress = ctx.progress;  // "progress": true
  ThrowIfStopped(ctx.stop);
  // Decompose in the object frame O (parts posed back into W on output).
  const geometry::Mesh mesh_O = geometry::Transformed(object.mesh_W, object.X_WO.inverse());
  const decomposition::DecompositionResult r = decomposition::Decompose(mesh_O, options, ctx.stop);
  ThrowIfStopped(ctx.stop);

  protocol::DecomposeResult result;
  const bool inline_meshes = request.output.value_or(protocol::DecomposeOutput::kInline) ==
                             protocol::DecomposeOutput::kInline;
  result.decomposition = ToWire(r, object.X_WO, inline_meshes);
  result.source = object.source;
  if (request.export_) result.files = ExportFiles(r, object.X_WO, *request.export_);
  result.decomposition.stats.elapsed_ms = Ms(t0, Clock::now());
  return protocol::Encode(result);
}

}  // namespace imap::server::handlers
