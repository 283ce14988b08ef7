#include "protocol/types/decompose.h"

#include <cctype>

#include "protocol/base64.h"
#include "protocol/params.h"
#include "protocol/types/result_fields.h"

namespace imap::protocol {

using nlohmann::json;
namespace rf = result_fields;

namespace {

const char* MethodName(DecompositionMethod m) {
  switch (m) {
    case DecompositionMethod::kAcd: return "acd";
    case DecompositionMethod::kIad: return "iad";
    case DecompositionMethod::kExact: return "exact";
  }
  return "acd";
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

json Plane(const Decomposition::Cut& c) { return {{"normal", ToJson(c.normal)}, {"point", ToJson(c.point)}}; }

}  // namespace

DecompositionOptions DecodeDecompositionOptions(const json& obj, std::string_view field) {
  const json& o = RequireObject(obj, field);
  DecompositionOptions opt;
  if (const auto method = GetStringOpt(o, field, "method")) {
    if (*method == "acd") {
      opt.method = DecompositionMethod::kAcd;
    } else if (*method == "iad") {
      opt.method = DecompositionMethod::kIad;
    } else if (*method == "exact") {
      opt.method = DecompositionMethod::kExact;
    } else {
      throw ParamError(std::string(field) + ".method must be \"acd\", \"iad\" or \"exact\", got \"" + *method + "\"");
    }
  }
  if (const json* m = FindMember(o, "lambda"))
    opt.lambda = GetPositiveNumberAtMost(*m, JoinField(field, "lambda"), kMaxCoordinate);
  if (const auto mode = GetStringOpt(o, field, "lambda_mode")) {
    if (*mode != "relative" && *mode != "absolute") {
      throw ParamError(std::string(field) + ".lambda_mode must be \"relative\" or \"absolute\", got \"" + *mode + "\"");
    }
    opt.lambda_mode = *mode == "absolute" ? LambdaMode::kAbsolute : LambdaMode::kRelative;
  }
  if (const json* m = FindMember(o, "max_parts"))
    opt.max_parts = static_cast<int>(GetInteger(*m, JoinField(field, "max_parts"), 1, 4096));
  // Volumes [m^3] (or a fraction of the object's volume) up to that of the working-range cube.
  if (const json* m = FindMember(o, "min_part_volume"))
    opt.min_part_volume = GetNumberIn(*m, JoinField(field, "min_part_volume"), 0.0, 1e13);
  if (const json* m = FindMember(o, "relative_min_volume"))
    opt.relative_min_volume = GetBool(*m, JoinField(field, "relative_min_volume"));
  if (const json* m = FindMember(o, "fan_steps"))
    opt.fan_steps = static_cast<int>(GetInteger(*m, JoinField(field, "fan_steps"), 0, 32));
  if (const json* iad = FindMember(o, "iad")) {
    const std::string f = JoinField(field, "iad");
    const json& i = RequireObject(*iad, f);
    CheckMembers(i, f, {"mode", "axes", "max_depth", "max_parts"});
    IadOptions io;
    if (const auto imode = GetStringOpt(i, f, "mode")) {
      if (*imode != "per_axis" && *imode != "recursive")
        throw ParamError(f + ".mode must be \"per_axis\" or \"recursive\", got \"" + *imode + "\"");
      io.mode = *imode == "recursive" ? IadMode::kRecursive : IadMode::kPerAxis;
    }
    if (const json* m = FindMember(i, "max_depth"))
      io.max_depth = static_cast<int>(GetInteger(*m, JoinField(f, "max_depth"), 1, 16));
    if (const json* m = FindMember(i, "max_parts"))
      io.max_parts = static_cast<int>(GetInteger(*m, JoinField(f, "max_parts"), 1, 4096));
    if (const json* axes = FindMember(i, "axes")) {
      if (!axes->is_array()) throw ParamError(f + ".axes must be an array of 0, 1, 2");
      const std::string af = JoinField(f, "axes");
      io.axes.emplace();
      for (std::size_t k = 0; k < axes->size(); ++k)
        io.axes->push_back(static_cast<int>(GetInteger((*axes)[k], IndexField(af, k), 0, 2)));
    }
    opt.iad = std::move(io);
  }
  if (const json* m = FindMember(o, "max_triangles"))
    opt.max_triangles = static_cast<int>(GetInteger(*m, JoinField(field, "max_triangles"), 4, 1000000));
  if (const json* m = FindMember(o, "repair")) opt.repair = GetBool(*m, JoinField(field, "repair"));
  return opt;
}

void EncodeInto(const DecompositionOptions& o, json& obj) {
  if (o.method) obj["method"] = MethodName(*o.method);
  if (o.lambda) obj["lambda"] = *o.lambda;
  if (o.lambda_mode) obj["lambda_mode"] = *o.lambda_mode == LambdaMode::kAbsolute ? "absolute" : "relative";
  if (o.max_parts) obj["max_parts"] = *o.max_parts;
  if (o.min_part_volume) obj["min_part_volume"] = *o.min_part_volume;
  if (o.relative_min_volume) obj["relative_min_volume"] = *o.relative_min_volume;
  if (o.fan_steps) obj["fan_steps"] = *o.fan_steps;
  if (o.iad) {
    json i = json::object();
    if (o.iad->mode) i["mode"] = *o.iad->mode == IadMode::kRecursive ? "recursive" : "per_axis";
    if (o.iad->axes) i["axes"] = *o.iad->axes;
    if (o.iad->max_depth) i["max_depth"] = *o.iad->max_depth;
    if (o.iad->max_parts) i["max_parts"] = *o.iad->max_parts;
    obj["iad"] = std::move(i);
  }
  if (o.max_triangles) obj["max_triangles"] = *o.max_triangles;
  if (o.repair) obj["repair"] = *o.repair;
}

DecomposeRequest DecodeDecomposeRequest(const json& params) {
  const json& p = RequireObject(params, "params");
  std::vector<std::string_view> known(kDecompositionOptionNames.begin(), kDecompositionOptionNames.end());
  known.insert(known.end(), {"object", "output", "export"});
  CheckMembers(p, "params", known, "Decompose");
  DecomposeRequest r;
  r.object = ParseObjectSpec(RequireMember(p, "params", "object"), "params.object");
  r.options = DecodeDecompositionOptions(p, "params");
  if (const auto output = GetStringOpt(p, "params", "output")) {
    if (*output != "inline" && *output != "summary")
      throw ParamError("params.output must be \"inline\" or \"summary\", got \"" + *output + "\"");
    r.output = *output == "summary" ? DecomposeOutput::kSummary : DecomposeOutput::kInline;
  }
  if (const json* ex = FindMember(p, "export")) {
    const json& e = RequireObject(*ex, "params.export");
    CheckMembers(e, "params.export", {"format", "single_file"});
    DecomposeRequest::Export out;
    out.format = GetString(RequireMember(e, "params.export", "format"), "params.export.format");
    const std::string f = Lower(out.format);
    if (f != "obj" && f != "stl" && f != "ply" && f != "glb") {
      throw ParamError("params.export.format must be \"obj\", \"stl\", \"ply\" or \"glb\", got \"" + out.format +
                       "\"");
    }
    if (const json* s = FindMember(e, "single_file")) out.single_file = GetBool(*s, "params.export.single_file");
    if (out.single_file.value_or(false) && out.format != "glb")
      throw ParamError("params.export.single_file needs format \"glb\"");
    r.export_ = std::move(out);
  }
  return r;
}

json Encode(const DecomposeRequest& r) {
  json j{{"object", ToJson(r.object)}};
  EncodeInto(r.options, j);
  if (r.output) j["output"] = *r.output == DecomposeOutput::kSummary ? "summary" : "inline";
  if (r.export_) {
    json e{{"format", r.export_->format}};
    if (r.export_->single_file) e["single_file"] = *r.export_->single_file;
    j["export"] = std::move(e);
  }
  return j;
}

Decomposition DecodeDecomposition(const json& value, std::string_view field) {
  const json& r = rf::Object(value, field);
  Decomposition d;
  d.method = rf::StringAt(r, field, "method");
  d.stop_reason = rf::StringAt(r, field, "stop_reason");
  d.partitions = rf::IntegerAt(r, field, "partitions");
  const std::string pf = JoinField(field, "parts");
  const json& parts = rf::Array(rf::Member(r, field, "parts"), pf);
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string f = IndexField(pf, i);
    const json& p = rf::Object(parts[i], f);
    Decomposition::Part part;
    part.volume = rf::NumberAt(p, f, "volume");
    part.hull_volume = rf::NumberAt(p, f, "hull_volume");
    part.concavity = rf::NumberAt(p, f, "concavity");
    part.triangles = rf::IntegerAt(p, f, "triangles");
    part.node = rf::IntegerAt(p, f, "node");
    part.partition = rf::IntegerAt(p, f, "partition");
    if (const json* m = rf::OptionalMember(p, "mesh")) part.mesh = rf::Mesh(*m, JoinField(f, "mesh"));
    d.parts.push_back(std::move(part));
  }
  const std::string tf = JoinField(field, "tree");
  const json& tree = rf::Array(rf::Member(r, field, "tree"), tf);
  for (std::size_t i = 0; i < tree.size(); ++i) {
    const std::string f = IndexField(tf, i);
    const json& n = rf::Object(tree[i], f);
    Decomposition::Node node;
    node.parent = rf::IntegerAt(n, f, "parent");
    node.children = rf::Integers(rf::Member(n, f, "children"), JoinField(f, "children"));
    node.part = rf::IntegerAt(n, f, "part");
    node.partition = rf::IntegerAt(n, f, "partition");
    node.depth = rf::IntegerAt(n, f, "depth");
    node.volume = rf::NumberAt(n, f, "volume");
    node.concavity = rf::NumberAt(n, f, "concavity");
    node.triangles = rf::IntegerAt(n, f, "triangles");
    if (const json* c = rf::OptionalMember(n, "cut")) {
      const std::string cf = JoinField(f, "cut");
      rf::Object(*c, cf);
      const std::string plf = JoinField(cf, "plane");
      const json& plane = rf::Object(rf::Member(*c, cf, "plane"), plf);
      Decomposition::Cut cut;
      cut.normal = rf::Vector3At(plane, plf, "normal");
      cut.point = rf::Vector3At(plane, plf, "point");
      cut.section_area = rf::NumberAt(*c, cf, "section_area");
      if (const json* no = rf::OptionalMember(*c, "notch")) {
        const std::string nf = JoinField(cf, "notch");
        rf::Object(*no, nf);
        cut.notch = Decomposition::Notch{rf::Vector3At(*no, nf, "a"), rf::Vector3At(*no, nf, "b"),
                                         rf::NumberAt(*no, nf, "concavity")};
      }
      node.cut = std::move(cut);
    }
    d.tree.push_back(std::move(node));
  }
  const std::string sf = JoinField(field, "stats");
  const json& s = rf::Object(rf::Member(r, field, "stats"), sf);
  d.stats.cuts = rf::IntegerAt(s, sf, "cuts");
  d.stats.candidate_planes = rf::IntegerAt(s, sf, "candidate_planes");
  d.stats.rejected_cuts = rf::IntegerAt(s, sf, "rejected_cuts");
  d.stats.hulls = rf::IntegerAt(s, sf, "hulls");
  d.stats.max_concavity = rf::NumberAt(s, sf, "max_concavity");
  d.stats.lambda = rf::NumberAt(s, sf, "lambda");
  d.stats.input_volume = rf::NumberAt(s, sf, "input_volume");
  d.stats.decompose_ms = rf::NumberAt(s, sf, "decompose_ms");
  d.stats.elapsed_ms = rf::OptionalNumberAt(s, sf, "elapsed_ms");
  if (const json* rep = rf::OptionalMember(r, "repaired")) d.repaired = rf::Strings(*rep, JoinField(field, "repaired"));
  return d;
}

json Encode(const Decomposition& d) {
  json parts = json::array();
  for (const Decomposition::Part& p : d.parts) {
    json j = {{"volume", p.volume},     {"hull_volume", p.hull_volume}, {"concavity", p.concavity},
              {"triangles", p.triangles}, {"node", p.node},             {"partition", p.partition}};
    if (p.mesh) j["mesh"] = ToJson(*p.mesh);
    parts.push_back(std::move(j));
  }
  json tree = json::array();
  for (const Decomposition::Node& n : d.tree) {
    json j = {{"parent", n.parent}, {"children", n.children}, {"part", n.part},         {"partition", n.partition},
              {"depth", n.depth},   {"volume", n.volume},     {"concavity", n.concavity}, {"triangles", n.triangles}};
    if (n.cut) {
      j["cut"] = {{"plane", Plane(*n.cut)}, {"section_area", n.cut->section_area}};
      if (n.cut->notch) {
        j["cut"]["notch"] = {{"a", ToJson(n.cut->notch->a)},
                             {"b", ToJson(n.cut->notch->b)},
                             {"concavity", n.cut->notch->concavity}};
      }
    }
    tree.push_back(std::move(j));
  }
  json stats{{"cuts", d.stats.cuts},
             {"candidate_planes", d.stats.candidate_planes},
             {"rejected_cuts", d.stats.rejected_cuts},
             {"hulls", d.stats.hulls},
             {"max_concavity", d.stats.max_concavity},
             {"lambda", d.stats.lambda},
             {"input_volume", d.stats.input_volume},
             {"decompose_ms", d.stats.decompose_ms}};
  if (d.stats.elapsed_ms) stats["elapsed_ms"] = *d.stats.elapsed_ms;
  json out = {{"method", d.method},         {"stop_reason", d.stop_reason}, {"partitions", d.partitions},
              {"parts", std::move(parts)}, {"tree", std::move(tree)},      {"stats", std::move(stats)}};
  if (d.repaired) out["repaired"] = *d.repaired;
  return out;
}

DecomposeResult DecodeDecomposeResult(const json& result) {
  DecomposeResult out;
  out.decomposition = DecodeDecomposition(result, "result");
  out.source = rf::StringAt(result, "result", "source");
  if (const json* files = rf::OptionalMember(result, "files")) {
    const json& a = rf::Array(*files, "result.files");
    out.files.emplace();
    for (std::size_t i = 0; i < a.size(); ++i) {
      const std::string f = IndexField("result.files", i);
      const json& e = rf::Object(a[i], f);
      DecomposeResult::File file;
      file.name = rf::StringAt(e, f, "name");
      file.part = rf::OptionalIntegerAt(e, f, "part");
      file.parts = rf::OptionalIntegerAt(e, f, "parts");
      const std::string bf = JoinField(f, "base64");
      auto bytes = DecodeBase64(rf::String(rf::Member(e, f, "base64"), bf));
      if (!bytes) throw ParamError(bf + " must be base64 (RFC 4648)");
      file.data = std::move(*bytes);
      out.files->push_back(std::move(file));
    }
  }
  out.scene_version = rf::OptionalIntegerAt(result, "result", "scene_version");
  return out;
}

json Encode(const DecomposeResult& r) {
  json out = Encode(r.decomposition);
  out["source"] = r.source;
  if (r.files) {
    json files = json::array();
    for (const DecomposeResult::File& f : *r.files) {
      json j{{"name", f.name}, {"base64", EncodeBase64(f.data)}};
      if (f.part) j["part"] = *f.part;
      if (f.parts) j["parts"] = *f.parts;
      files.push_back(std::move(j));
    }
    out["files"] = std::move(files);
  }
  rf::EncodeSceneVersion(out, r.scene_version);
  return out;
}

}  // namespace imap::protocol
