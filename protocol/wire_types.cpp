#include "protocol/wire_types.h"

#include <cmath>

#include "protocol/base64.h"
#include "protocol/params.h"

namespace imap::protocol {

using nlohmann::json;

Vec3 ParseVec3(const json& j, std::string_view field) {
  if (!j.is_array() || j.size() != 3) ThrowParamError(field, "must be an array of 3 numbers", j);
  Vec3 v{};
  for (std::size_t i = 0; i < 3; ++i) {
    if (!j[i].is_number() || !std::isfinite(j[i].get<double>()))
      ThrowParamError(field, "must be an array of 3 finite numbers", j);
    v[i] = j[i].get<double>();
  }
  return v;
}

Vec3 ParsePoint(const json& j, std::string_view field) {
  const Vec3 v = ParseVec3(j, field);
  for (const double c : v) {
    if (!(std::abs(c) <= kMaxCoordinate))
      ThrowParamError(field, "must be [x, y, z] with |x|, |y|, |z| <= " + json(kMaxCoordinate).dump() + " m", j);
  }
  return v;
}

Pose ParsePose(const json& j, std::string_view field) {
  if (!j.is_object()) ThrowParamError(field, "must be an object {\"position\":[x,y,z],\"orientation\":{x,y,z,w}}", j);
  CheckMembers(j, field, {"position", "orientation"});
  Pose pose;
  if (const json* p = FindMember(j, "position")) pose.position = ParsePoint(*p, JoinField(field, "position"));
  if (const json* o = FindMember(j, "orientation")) {
    const std::string of = JoinField(field, "orientation");
    if (!o->is_object()) ThrowParamError(of, "must be an object {\"x\",\"y\",\"z\",\"w\"}", *o);
    CheckMembers(*o, of, {"x", "y", "z", "w"});
    Quaternion q;
    q.x = GetNumber(RequireMember(*o, of, "x"), JoinField(of, "x"));
    q.y = GetNumber(RequireMember(*o, of, "y"), JoinField(of, "y"));
    q.z = GetNumber(RequireMember(*o, of, "z"), JoinField(of, "z"));
    q.w = GetNumber(RequireMember(*o, of, "w"), JoinField(of, "w"));
    const double n = std::sqrt(q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w);
    if (!(n > 1e-9) || !std::isfinite(n)) ThrowParamError(of, "must be a non-zero quaternion", *o);
    q = {q.x / n, q.y / n, q.z / n, q.w / n};
    pose.orientation = q;
  }
  return pose;
}

Configuration ParseConfiguration(const json& j, std::string_view field) {
  if (!j.is_object()) ThrowParamError(field, "must be an object keyed by joint name", j);
  Configuration q;
  for (const auto& [name, value] : j.items())
    q[name] = GetNumberIn(value, JoinField(field, name), -kMaxJointValue, kMaxJointValue);
  return q;
}

MeshData ParseMeshData(const json& j, std::string_view field) {
  if (!j.is_object()) ThrowParamError(field, "must be an object {\"vertices\":[...],\"triangles\":[...]}", j);
  CheckMembers(j, field, {"vertices", "triangles"});
  const std::string vf = JoinField(field, "vertices");
  const std::string tf = JoinField(field, "triangles");
  const json& vs = RequireMember(j, field, "vertices");
  const json& ts = RequireMember(j, field, "triangles");
  if (!vs.is_array()) ThrowParamError(vf, "must be an array of [x,y,z]", vs);
  if (!ts.is_array()) ThrowParamError(tf, "must be an array of [i,j,k]", ts);
  MeshData mesh;
  mesh.vertices.reserve(vs.size());
  for (std::size_t i = 0; i < vs.size(); ++i) {
    const json& v = vs[i];
    if (!v.is_array() || v.size() != 3) ThrowParamError(IndexField(vf, i), "must be an array of 3 numbers", v);
    Vec3 p{};
    for (std::size_t k = 0; k < 3; ++k) {
      // NaN/Inf cannot be written in JSON; nlohmann parses them from nothing, but a client
      // library may send null for NaN: both are refused with the vertex index.
      if (!v[k].is_number() || !std::isfinite(v[k].get<double>()))
        ThrowParamError(IndexField(vf, i), "must be 3 finite numbers (vertex " + std::to_string(i) + " is not)", v);
      p[k] = v[k].get<double>();
    }
    mesh.vertices.push_back(p);
  }
  const long long nv = static_cast<long long>(mesh.vertices.size());
  mesh.triangles.reserve(ts.size());
  for (std::size_t f = 0; f < ts.size(); ++f) {
    const json& t = ts[f];
    if (!t.is_array() || t.size() != 3) ThrowParamError(IndexField(tf, f), "must be an array of 3 vertex indices", t);
    std::array<int32_t, 3> tri{};
    for (std::size_t k = 0; k < 3; ++k) {
      if (!(t[k].is_number_integer() || t[k].is_number_unsigned()) || t[k].get<long long>() < 0 ||
          t[k].get<long long>() >= nv)
        ThrowParamError(IndexField(tf, f), "must hold vertex indices in [0, " + std::to_string(nv) + ")", t);
      tri[k] = static_cast<int32_t>(t[k].get<long long>());
    }
    mesh.triangles.push_back(tri);
  }
  return mesh;
}

bool IsSafeRelativePath(std::string_view path) {
  if (path.empty() || path.front() == '/' || path.find('\\') != std::string_view::npos ||
      path.find('\0') != std::string_view::npos)
    return false;
  if (path.size() >= 2 && path[1] == ':') return false;  // C:...
  std::size_t start = 0;
  bool first = true;
  while (start <= path.size()) {
    std::size_t end = path.find('/', start);
    if (end == std::string_view::npos) end = path.size();
    const std::string_view part = path.substr(start, end - start);
    if (part == "..") return false;
    if ((part.empty() || part == ".") && !(first && part == ".")) return false;
    first = false;
    start = end + 1;
  }
  return true;
}

ObjectSpec ParseObjectSpec(const json& j, std::string_view field) {
  if (!j.is_object())
    ThrowParamError(field, "must be an object with one of scene_object, file, mesh, data, shape", j);
  static constexpr const char* kKinds[] = {"scene_object", "file", "mesh", "data", "shape"};
  int found = 0;
  for (const char* k : kKinds) found += FindMember(j, k) != nullptr;
  // No kind: a misspelt one is the likeliest cause, named before the count.
  if (found == 0) CheckMembers(j, field, {"scene_object", "file", "mesh", "data", "format", "shape", "params", "pose", "scale"});
  if (found != 1)
    throw ParamError(std::string(field) +
                     " must have exactly one of \"scene_object\", \"file\", \"mesh\", \"data\", \"shape\" (found " +
                     std::to_string(found) + ")");
  if (FindMember(j, "scene_object")) {
    CheckMembers(j, field, {"scene_object", "pose", "scale"});
  } else if (FindMember(j, "file")) {
    CheckMembers(j, field, {"file", "pose", "scale"});
  } else if (FindMember(j, "mesh")) {
    CheckMembers(j, field, {"mesh", "pose", "scale"});
  } else if (FindMember(j, "data")) {
    CheckMembers(j, field, {"data", "format", "pose", "scale"});
  } else {
    CheckMembers(j, field, {"shape", "params", "pose", "scale"});
  }
  ObjectSpec spec;
  if (const json* m = FindMember(j, "scene_object")) {
    spec.kind = ObjectSpec::Kind::kSceneObject;
    spec.name = GetString(*m, JoinField(field, "scene_object"));
  } else if (const json* f = FindMember(j, "file")) {
    spec.kind = ObjectSpec::Kind::kFile;
    spec.file = GetString(*f, JoinField(field, "file"));
    if (!IsSafeRelativePath(spec.file))
      ThrowParamError(JoinField(field, "file"),
                      "must be a path relative to the models root (no absolute path, no \"..\")", *f);
  } else if (const json* me = FindMember(j, "mesh")) {
    spec.kind = ObjectSpec::Kind::kMesh;
    spec.mesh = ParseMeshData(*me, JoinField(field, "mesh"));
  } else if (const json* d = FindMember(j, "data")) {
    spec.kind = ObjectSpec::Kind::kData;
    const std::string df = JoinField(field, "data");
    auto bytes = DecodeBase64(GetString(*d, df));
    if (!bytes) throw ParamError(df + " must be base64 (RFC 4648)");
    spec.data = std::move(*bytes);
    const std::string ff = JoinField(field, "format");
    spec.format = GetString(RequireMember(j, field, "format"), ff);
    if (spec.format != "stl" && spec.format != "obj" && spec.format != "ply" && spec.format != "off" &&
        spec.format != "glb")
      ThrowParamError(ff, "must be one of stl, obj, ply, off, glb", j.at("format"));
  } else {
    const json& s = *FindMember(j, "shape");
    spec.kind = ObjectSpec::Kind::kShape;
    spec.shape = GetString(s, JoinField(field, "shape"));
    if (const json* p = FindMember(j, "params")) spec.shape_params = RequireObject(*p, JoinField(field, "params"));
  }
  if (const json* p = FindMember(j, "pose")) spec.pose = ParsePose(*p, JoinField(field, "pose"));
  spec.scale = GetNumberInOr(j, field, "scale", kMinScale, kMaxScale, 1.0);
  return spec;
}

json ToJson(const Vec3& v) { return json::array({v[0], v[1], v[2]}); }

json ToJson(const Pose& pose) {
  return json{{"position", ToJson(pose.position)},
              {"orientation",
               {{"x", pose.orientation.x}, {"y", pose.orientation.y}, {"z", pose.orientation.z}, {"w", pose.orientation.w}}}};
}

json ToJson(const Configuration& q) {
  json j = json::object();
  for (const auto& [name, value] : q) j[name] = value;
  return j;
}

json ToJson(const MeshData& mesh) {
  json vs = json::array();
  for (const Vec3& v : mesh.vertices) vs.push_back(ToJson(v));
  json ts = json::array();
  for (const auto& t : mesh.triangles) ts.push_back(json::array({t[0], t[1], t[2]}));
  return json{{"vertices", std::move(vs)}, {"triangles", std::move(ts)}};
}

json ToJson(const ObjectSpec& spec) {
  json j;
  switch (spec.kind) {
    case ObjectSpec::Kind::kSceneObject: j["scene_object"] = spec.name; break;
    case ObjectSpec::Kind::kFile: j["file"] = spec.file; break;
    case ObjectSpec::Kind::kMesh: j["mesh"] = ToJson(spec.mesh); break;
    case ObjectSpec::Kind::kData:
      j["data"] = EncodeBase64(spec.data);
      j["format"] = spec.format;
      break;
    case ObjectSpec::Kind::kShape:
      j["shape"] = spec.shape;
      if (!spec.shape_params.empty()) j["params"] = spec.shape_params;
      break;
  }
  if (spec.pose) j["pose"] = ToJson(*spec.pose);
  if (spec.scale != 1.0) j["scale"] = spec.scale;
  return j;
}

}  // namespace imap::protocol
