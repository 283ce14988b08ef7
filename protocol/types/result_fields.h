#pragma once
/// @file
/// Type-checked reading of reply members for the result decoders of protocol/types: each
/// throws ParamError naming the member by its JSON path ("result.stats.elapsed_ms must be a
/// number, got \"x\""). Unknown members are never looked at (a newer server may add some).

#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "protocol/wire_types.h"

namespace imap::protocol::result_fields {

/// `value` when it is an object; throws "<field> must be an object".
const nlohmann::json& Object(const nlohmann::json& value, std::string_view field);
/// `value` when it is an array; throws "<field> must be an array".
const nlohmann::json& Array(const nlohmann::json& value, std::string_view field);
/// The member `key` of object `obj` (at path `field`); throws "<field>.<key> is required" when
/// it is absent or null.
const nlohmann::json& Member(const nlohmann::json& obj, std::string_view field, std::string_view key);
/// The member `key` of `obj`, or nullptr when absent or null.
const nlohmann::json* OptionalMember(const nlohmann::json& obj, std::string_view key);

/// A JSON number (integer or floating point).
double Number(const nlohmann::json& value, std::string_view field);
/// A JSON integer.
int64_t Integer(const nlohmann::json& value, std::string_view field);
/// A JSON boolean.
bool Bool(const nlohmann::json& value, std::string_view field);
/// A JSON string.
std::string String(const nlohmann::json& value, std::string_view field);
/// An array of strings.
std::vector<std::string> Strings(const nlohmann::json& value, std::string_view field);
/// An array of integers.
std::vector<int64_t> Integers(const nlohmann::json& value, std::string_view field);
/// [x, y, z], three numbers.
Vec3 Vector3(const nlohmann::json& value, std::string_view field);
/// [[a, b, c], [d, e, f], [g, h, i]], three rows of three numbers.
std::array<Vec3, 3> Matrix3(const nlohmann::json& value, std::string_view field);
/// {"vertices": [[x, y, z], ...], "triangles": [[i, j, k], ...]}.
MeshData Mesh(const nlohmann::json& value, std::string_view field);

/// Member shorthands: the member `key` of `obj` read as above (required).
double NumberAt(const nlohmann::json& obj, std::string_view field, std::string_view key);
int64_t IntegerAt(const nlohmann::json& obj, std::string_view field, std::string_view key);
bool BoolAt(const nlohmann::json& obj, std::string_view field, std::string_view key);
std::string StringAt(const nlohmann::json& obj, std::string_view field, std::string_view key);
std::vector<std::string> StringsAt(const nlohmann::json& obj, std::string_view field, std::string_view key);
Vec3 Vector3At(const nlohmann::json& obj, std::string_view field, std::string_view key);

/// Sets "scene_version" of a result object: the version, or null when unset.
void EncodeSceneVersion(nlohmann::json& result, const std::optional<int64_t>& version);

/// Optional-member shorthands: nullopt when the member is absent or null.
std::optional<double> OptionalNumberAt(const nlohmann::json& obj, std::string_view field, std::string_view key);
std::optional<int64_t> OptionalIntegerAt(const nlohmann::json& obj, std::string_view field, std::string_view key);
std::optional<std::string> OptionalStringAt(const nlohmann::json& obj, std::string_view field, std::string_view key);
std::optional<Vec3> OptionalVector3At(const nlohmann::json& obj, std::string_view field, std::string_view key);
std::optional<std::array<Vec3, 3>> OptionalMatrix3At(const nlohmann::json& obj, std::string_view field,
                                                     std::string_view key);

/// [[a, b, c], ...] of a 3x3 matrix given by rows.
nlohmann::json ToJson(const std::array<Vec3, 3>& rows);

}  // namespace imap::protocol::result_fields
