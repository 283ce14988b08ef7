#include "protocol/types/result_fields.h"

#include "protocol/params.h"

namespace imap::protocol::result_fields {

using nlohmann::json;

const json& Object(const json& value, std::string_view field) {
  if (!value.is_object()) ThrowParamError(field, "must be an object", value);
  return value;
}

const json& Array(const json& value, std::string_view field) {
  if (!value.is_array()) ThrowParamError(field, "must be an array", value);
  return value;
}

const json* OptionalMember(const json& obj, std::string_view key) { return FindMember(obj, key); }

const json& Member(const json& obj, std::string_view field, std::string_view key) {
  return RequireMember(obj, field, key);
}

double Number(const json& value, std::string_view field) {
  if (!value.is_number()) ThrowParamError(field, "must be a number", value);
  return value.get<double>();
}

int64_t Integer(const json& value, std::string_view field) {
  if (!value.is_number_integer()) ThrowParamError(field, "must be an integer", value);
  return value.get<int64_t>();
}

bool Bool(const json& value, std::string_view field) {
  if (!value.is_boolean()) ThrowParamError(field, "must be a boolean", value);
  return value.get<bool>();
}

std::string String(const json& value, std::string_view field) {
  if (!value.is_string()) ThrowParamError(field, "must be a string", value);
  return value.get<std::string>();
}

std::vector<std::string> Strings(const json& value, std::string_view field) {
  std::vector<std::string> out;
  const json& a = Array(value, field);
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(String(a[i], IndexField(field, i)));
  return out;
}

std::vector<int64_t> Integers(const json& value, std::string_view field) {
  std::vector<int64_t> out;
  const json& a = Array(value, field);
  for (std::size_t i = 0; i < a.size(); ++i) out.push_back(Integer(a[i], IndexField(field, i)));
  return out;
}

Vec3 Vector3(const json& value, std::string_view field) {
  if (!value.is_array() || value.size() != 3) ThrowParamError(field, "must be an array of 3 numbers", value);
  return {Number(value[0], IndexField(field, 0)), Number(value[1], IndexField(field, 1)),
          Number(value[2], IndexField(field, 2))};
}

std::array<Vec3, 3> Matrix3(const json& value, std::string_view field) {
  if (!value.is_array() || value.size() != 3) ThrowParamError(field, "must be an array of 3 rows", value);
  return {Vector3(value[0], IndexField(field, 0)), Vector3(value[1], IndexField(field, 1)),
          Vector3(value[2], IndexField(field, 2))};
}

MeshData Mesh(const json& value, std::string_view field) {
  const json& m = Object(value, field);
  MeshData mesh;
  const std::string vf = JoinField(field, "vertices");
  const json& vs = Array(Member(m, field, "vertices"), vf);
  for (std::size_t i = 0; i < vs.size(); ++i) mesh.vertices.push_back(Vector3(vs[i], IndexField(vf, i)));
  const std::string tf = JoinField(field, "triangles");
  const json& ts = Array(Member(m, field, "triangles"), tf);
  for (std::size_t i = 0; i < ts.size(); ++i) {
    const std::string f = IndexField(tf, i);
    if (!ts[i].is_array() || ts[i].size() != 3) ThrowParamError(f, "must be an array of 3 integers", ts[i]);
    std::array<int32_t, 3> t{};
    for (std::size_t k = 0; k < 3; ++k) t[k] = static_cast<int32_t>(Integer(ts[i][k], IndexField(f, k)));
    mesh.triangles.push_back(t);
  }
  return mesh;
}

double NumberAt(const json& obj, std::string_view field, std::string_view key) {
  return Number(Member(obj, field, key), JoinField(field, key));
}
int64_t IntegerAt(const json& obj, std::string_view field, std::string_view key) {
  return Integer(Member(obj, field, key), JoinField(field, key));
}
bool BoolAt(const json& obj, std::string_view field, std::string_view key) {
  return Bool(Member(obj, field, key), JoinField(field, key));
}
std::string StringAt(const json& obj, std::string_view field, std::string_view key) {
  return String(Member(obj, field, key), JoinField(field, key));
}
std::vector<std::string> StringsAt(const json& obj, std::string_view field, std::string_view key) {
  return Strings(Member(obj, field, key), JoinField(field, key));
}
Vec3 Vector3At(const json& obj, std::string_view field, std::string_view key) {
  return Vector3(Member(obj, field, key), JoinField(field, key));
}

std::optional<double> OptionalNumberAt(const json& obj, std::string_view field, std::string_view key) {
  const json* m = OptionalMember(obj, key);
  if (m == nullptr) return std::nullopt;
  return Number(*m, JoinField(field, key));
}
std::optional<int64_t> OptionalIntegerAt(const json& obj, std::string_view field, std::string_view key) {
  const json* m = OptionalMember(obj, key);
  if (m == nullptr) return std::nullopt;
  return Integer(*m, JoinField(field, key));
}
std::optional<std::string> OptionalStringAt(const json& obj, std::string_view field, std::string_view key) {
  const json* m = OptionalMember(obj, key);
  if (m == nullptr) return std::nullopt;
  return String(*m, JoinField(field, key));
}
std::optional<Vec3> OptionalVector3At(const json& obj, std::string_view field, std::string_view key) {
  const json* m = OptionalMember(obj, key);
  if (m == nullptr) return std::nullopt;
  return Vector3(*m, JoinField(field, key));
}
std::optional<std::array<Vec3, 3>> OptionalMatrix3At(const json& obj, std::string_view field, std::string_view key) {
  const json* m = OptionalMember(obj, key);
  if (m == nullptr) return std::nullopt;
  return Matrix3(*m, JoinField(field, key));
}

json ToJson(const std::array<Vec3, 3>& rows) {
  json out = json::array();
  for (const Vec3& r : rows) out.push_back(protocol::ToJson(r));
  return out;
}

void EncodeSceneVersion(json& result, const std::optional<int64_t>& version) {
  result["scene_version"] = version ? json(*version) : json(nullptr);
}

}  // namespace imap::protocol::result_fields
