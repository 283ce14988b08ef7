// Decompose {"object": <object spec>, "method": "acd"|"iad"|"exact", ...options,
//            "output": "inline"|"summary", "export": {"format": "obj"|"stl"|"ply"|"glb", "single_file": bool}}:
// object decomposition of thesis chapter 4 (core/decomposition/decomposition.h). Parts are in
// the world frame; inline meshes as vertex/triangle arrays, exports as base64 files (one per
// part, or one GLB holding every part as its own node) — the server never writes files for a request.
#include <fmt/format.h>

#include <chrono>

#include "core/decomposition/decomposition.h"
#include "core/decomposition/parts_glb.h"
#include "core/geometry/mesh_io.h"
#include "protocol/base64.h"
#include "protocol/error_codes.h"
#include "protocol/params.h"
#include "server/handlers/decomposition_json.h"
#include "server/handlers/object_resolver.h"
#include "server/request_context.h"
#include "server/rpc_error.h"

namespace imap::server::handlers {

namespace {
using nlohmann::json;
using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double, std::milli>(b - a).count(); }
}  // namespace

json HandleDecompose(RequestContext& ctx) {
  const auto t0 = Clock::now();
  const json& params = protocol::RequireObject(ctx.params, "params");
  std::vector<std::string_view> known(kDecompositionOptionNames.begin(), kDecompositionOptionNames.end());
  known.insert(known.end(), {"object", "output", "export"});
  protocol::CheckMembers(params, "params", known, "Decompose");
  const protocol::ObjectSpec spec =
      protocol::ParseObjectSpec(protocol::RequireMember(params, "params", "object"), "params.object");
  decomposition::DecompositionOptions options = ParseDecompositionOptions(params, "params");
  options.progress = ctx.progress;  // "progress": true
  const std::string output = protocol::GetStringOpt(params, "params", "output").value_or("inline");
  if (output != "inline" && output != "summary") {
    throw protocol::ParamError(fmt::format("params.output must be \"inline\" or \"summary\", got \"{}\"", output));
  }
  std::optional<geometry::MeshFormat> export_format;
  bool single = false;
  if (const json* ex = protocol::FindMember(params, "export")) {
    const json& e = protocol::RequireObject(*ex, "params.export");
    protocol::CheckMembers(e, "params.export", {"format", "single_file"});
    const std::string f = protocol::GetString(protocol::RequireMember(e, "params.export", "format"), "params.export.format");
    export_format = geometry::MeshFormatFromExtension("part." + f);
    if (!export_format || f == "off") {
      throw protocol::ParamError(
          fmt::format("params.export.format must be \"obj\", \"stl\", \"ply\" or \"glb\", got \"{}\"", f));
    }
    single = protocol::GetBoolOr(e, "params.export", "single_file", false);
    if (single && f != "glb") throw protocol::ParamError("params.export.single_file needs format \"glb\"");
  }
  const ResolvedObject object = ResolveObject(spec, ctx.server, "params.object", &ctx.stop);
  ThrowIfStopped(ctx.stop);
  // Decompose in the object frame O (parts posed back into W on output).
  const geometry::Mesh mesh_O = geometry::Transformed(object.mesh_W, object.X_WO.inverse());
  const decomposition::DecompositionResult r = decomposition::Decompose(mesh_O, options, ctx.stop);
  ThrowIfStopped(ctx.stop);

  json result = DecompositionJson(r, object.X_WO, output == "inline");
  result["source"] = object.source;
  if (export_format) {
    json files = json::array();
    const std::string ext = protocol::GetString(params["export"]["format"], "params.export.format");
    if (single) {
      decomposition::DecompositionResult posed = r;  // parts in W, like every other output
      for (decomposition::Part& p : posed.parts) p.mesh = geometry::Transformed(std::move(p.mesh), object.X_WO);
      files.push_back({{"name", "parts.glb"},
                       {"parts", posed.parts.size()},
                       {"base64", protocol::EncodeBase64(decomposition::ExportPartsGlbToMemory(posed))}});
    }
    for (std::size_t i = 0; i < r.parts.size() && !single; ++i) {
      const geometry::Mesh part_W = geometry::Transformed(r.parts[i].mesh, object.X_WO);
      files.push_back({{"name", fmt::format("part_{}.{}", i, ext)},
                       {"part", i},
                       {"base64", protocol::EncodeBase64(geometry::SaveMeshToMemory(part_W, *export_format))}});
    }
    result["files"] = std::move(files);
  }
  result["stats"]["elapsed_ms"] = Ms(t0, Clock::now());
  return result;
}

}  // namespace imap::server::handlers
