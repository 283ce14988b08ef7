#include "server/handlers/decomposition_json.h"

#include <fmt/format.h>

#include "protocol/params.h"
#include "protocol/wire_types.h"

namespace imap::server::handlers {

using nlohmann::json;

namespace {

json Vec(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

}  // namespace

decomposition::DecompositionOptions ParseDecompositionOptions(const json& obj, std::string_view field) {
  namespace d = decomposition;
  const json& o = protocol::RequireObject(obj, field);
  d::DecompositionOptions opt;
  const std::string method = protocol::GetStringOpt(o, field, "method").value_or("acd");
  if (method == "acd") {
    opt.method = d::Method::kApproximateConvex;
  } else if (method == "iad") {
    opt.method = d::Method::kInertialAxis;
  } else if (method == "exact") {
    opt.method = d::Method::kExact;
  } else {
    throw protocol::ParamError(
        fmt::format("{}.method must be \"acd\", \"iad\" or \"exact\", got \"{}\"", field, method));
  }
  d::AcdOptions& a = opt.acd;
  a.lambda = protocol::GetPositiveNumberAtMostOr(o, field, "lambda", protocol::kMaxCoordinate, a.lambda);
  const std::string mode = protocol::GetStringOpt(o, field, "lambda_mode").value_or("relative");
  if (mode != "relative" && mode != "absolute") {
    throw protocol::ParamError(fmt::format("{}.lambda_mode must be \"relative\" or \"absolute\", got \"{}\"", field, mode));
  }
  a.lambda_mode = mode == "absolute" ? d::LambdaMode::kAbsolute : d::LambdaMode::kRelative;
  a.max_parts = static_cast<int>(protocol::GetIntegerOr(o, field, "max_parts", 1, 4096, a.max_parts));
  // Volumes [m^3] (or a fraction of the object's volume) up to that of the working-range cube.
  a.min_part_volume = protocol::GetNumberInOr(o, field, "min_part_volume", 0.0, 1e13, a.min_part_volume);
  a.relative_min_volume = protocol::GetBoolOr(o, field, "relative_min_volume", a.relative_min_volume);
  a.fan_steps = static_cast<int>(protocol::GetIntegerOr(o, field, "fan_steps", 0, 32, a.fan_steps));
  if (const json* iad = protocol::FindMember(o, "iad")) {
    const std::string f = protocol::JoinField(field, "iad");
    const json& i = protocol::RequireObject(*iad, f);
    protocol::CheckMembers(i, f, {"mode", "axes", "max_depth", "max_parts"});
    const std::string imode = protocol::GetStringOpt(i, f, "mode").value_or("per_axis");
    if (imode != "per_axis" && imode != "recursive") {
      throw protocol::ParamError(fmt::format("{}.mode must be \"per_axis\" or \"recursive\", got \"{}\"", f, imode));
    }
    opt.iad.mode = imode == "recursive" ? d::IadMode::kRecursive : d::IadMode::kPerAxis;
    opt.iad.max_depth = static_cast<int>(protocol::GetIntegerOr(i, f, "max_depth", 1, 16, opt.iad.max_depth));
    opt.iad.max_parts = static_cast<int>(protocol::GetIntegerOr(i, f, "max_parts", 1, 4096, opt.iad.max_parts));
    if (const json* axes = protocol::FindMember(i, "axes")) {
      if (!axes->is_array()) throw protocol::ParamError(fmt::format("{}.axes must be an array of 0, 1, 2", f));
      opt.iad.axes.clear();
      for (std::size_t k = 0; k < axes->size(); ++k) {
        opt.iad.axes.push_back(static_cast<int>(protocol::GetInteger((*axes)[k], protocol::IndexField(
                                                                                     protocol::JoinField(f, "axes"), k),
                                                                     0, 2)));
      }
    }
  }
  opt.exact.max_triangles =
      static_cast<int>(protocol::GetIntegerOr(o, field, "max_triangles", 4, 1000000, opt.exact.max_triangles));
  opt.repair = protocol::GetBoolOr(o, field, "repair", opt.repair);
  return opt;
}

json DecompositionJson(const decomposition::DecompositionResult& r, const Eigen::Isometry3d& X_WO, bool meshes) {
  json parts = json::array();
  for (const decomposition::Part& p : r.parts) {
    json j = {{"volume", p.volume},     {"hull_volume", p.hull_volume}, {"concavity", p.concavity},
              {"triangles", p.num_triangles}, {"node", p.node},      {"partition", p.partition}};
    if (meshes) {
      json v = json::array(), t = json::array();
      for (const Eigen::Vector3d& x : p.mesh.vertices) v.push_back(Vec(X_WO * x));
      for (const Eigen::Vector3i& f : p.mesh.triangles) t.push_back(json::array({f[0], f[1], f[2]}));
      j["mesh"] = {{"vertices", v}, {"triangles", t}};
    }
    parts.push_back(std::move(j));
  }
  json tree = json::array();
  for (const decomposition::TreeNode& n : r.tree) {
    json j = {{"parent", n.parent}, {"children", n.children}, {"part", n.part},     {"partition", n.partition},
              {"depth", n.depth},   {"volume", n.volume},     {"concavity", n.concavity}, {"triangles", n.num_triangles}};
    if (n.cut) {
      const Eigen::Vector3d normal = X_WO.linear() * n.plane.normal;
      const Eigen::Vector3d point = X_WO * (n.plane.normal * n.plane.offset);
      j["cut"] = {{"plane", {{"normal", Vec(normal)}, {"point", Vec(point)}}}, {"section_area", n.section_area}};
      if (n.notch) {
        j["cut"]["notch"] = {{"a", Vec(X_WO * n.notch->first)},
                             {"b", Vec(X_WO * n.notch->second)},
                             {"concavity", n.notch_concavity}};
      }
    }
    tree.push_back(std::move(j));
  }
  json result = {{"method", decomposition::MethodName(r.method)},
                 {"stop_reason", decomposition::StopReasonName(r.stop_reason)},
                 {"partitions", r.num_partitions},
                 {"parts", parts},
                 {"tree", tree},
                 {"stats",
                  {{"cuts", r.stats.cuts},
                   {"candidate_planes", r.stats.candidate_planes},
                   {"rejected_cuts", r.stats.rejected_cuts},
                   {"hulls", r.stats.hulls},
                   {"max_concavity", r.stats.max_concavity},
                   {"lambda", r.stats.lambda},
                   {"input_volume", r.stats.input_volume},
                   {"decompose_ms", 1e3 * r.stats.seconds}}}};
  if (r.repair) result["repaired"] = r.repair->actions;
  return result;
}

}  // namespace imap::server::handlers
