#pragma once
/// @file
/// Typed access to request params with errors that name the offending field
/// ("params.density must be a positive number, got \"x\""). The server's dispatcher maps
/// ParamError to -32602 (invalid params) with its message.

#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>

namespace imap::protocol {

/// Bad params: the message names the field (a JSON path like "params.object.scale").
class ParamError : public std::invalid_argument {
 public:
  explicit ParamError(const std::string& what) : std::invalid_argument(what) {}
};

/// Throws ParamError("<field> <requirement>, got <value>").
[[noreturn]] void ThrowParamError(std::string_view field, std::string_view requirement,
                                  const nlohmann::json& got);

/// `params` as an object: an object passes, null/absent becomes {}, anything else throws.
const nlohmann::json& RequireObject(const nlohmann::json& value, std::string_view field);

/// The member `key` of object `obj` at path `field`; throws "<field>.<key> is required".
const nlohmann::json& RequireMember(const nlohmann::json& obj, std::string_view field,
                                    std::string_view key);
/// The member or nullptr when absent (or null).
const nlohmann::json* FindMember(const nlohmann::json& obj, std::string_view key);

/// Joins a path and a key: JoinField("params", "object") == "params.object".
std::string JoinField(std::string_view field, std::string_view key);
/// Indexes a path: IndexField("params.mesh.vertices", 3) == "params.mesh.vertices[3]".
std::string IndexField(std::string_view field, std::size_t index);

/// A finite number.
double GetNumber(const nlohmann::json& value, std::string_view field);
/// A finite number > 0.
double GetPositiveNumber(const nlohmann::json& value, std::string_view field);
/// An integer in [lo, hi].
long long GetInteger(const nlohmann::json& value, std::string_view field, long long lo, long long hi);
/// A string.
std::string GetString(const nlohmann::json& value, std::string_view field);
/// A boolean.
bool GetBool(const nlohmann::json& value, std::string_view field);

/// Optional-member variants: the default when absent or null.
double GetNumberOr(const nlohmann::json& obj, std::string_view field, std::string_view key, double def);
double GetPositiveNumberOr(const nlohmann::json& obj, std::string_view field, std::string_view key,
                           double def);
long long GetIntegerOr(const nlohmann::json& obj, std::string_view field, std::string_view key,
                       long long lo, long long hi, long long def);
bool GetBoolOr(const nlohmann::json& obj, std::string_view field, std::string_view key, bool def);
std::optional<std::string> GetStringOpt(const nlohmann::json& obj, std::string_view field,
                                        std::string_view key);

}  // namespace imap::protocol
