#pragma once
/// @file
/// Typed access to request params with errors that name the offending field
/// ("params.density must be a positive number, got \"x\""). The server's dispatcher maps
/// ParamError to -32602 (invalid params) with its message.

#include <cstddef>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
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

/// Damerau-Levenshtein distance (optimal string alignment: insertions, deletions,
/// substitutions and transpositions of adjacent characters) between `a` and `b`, ASCII
/// letters compared case-insensitively.
std::size_t EditDistance(std::string_view a, std::string_view b);

/// The name of `known` nearest to `name` by EditDistance when it is close enough to be a
/// typo: at most max(2, |known name| / 3) edits and fewer edits than either name has
/// characters; the first such name on a tie, nullopt when none is close.
std::optional<std::string_view> ClosestName(std::string_view name, std::span<const std::string_view> known);

/// Refuses a member of object `obj` (at path `field`) that is not in `known`, with
/// "<field>.<key> is not a parameter of <owner>; did you mean <closest>?" when `field`'s
/// last component is "params" (a method's params, a shape's params), "is not a member of
/// <owner>" otherwise; without a close name the known ones are listed instead. An empty
/// `owner` means `field`. Does nothing when `obj` is not an object (its type is checked by
/// the caller).
void CheckMembers(const nlohmann::json& obj, std::string_view field, std::span<const std::string_view> known,
                  std::string_view owner = {});
void CheckMembers(const nlohmann::json& obj, std::string_view field, std::initializer_list<std::string_view> known,
                  std::string_view owner = {});

/// Joins a path and a key: JoinField("params", "object") == "params.object".
std::string JoinField(std::string_view field, std::string_view key);
/// Indexes a path: IndexField("params.mesh.vertices", 3) == "params.mesh.vertices[3]".
std::string IndexField(std::string_view field, std::size_t index);

/// A finite number.
double GetNumber(const nlohmann::json& value, std::string_view field);
/// A finite number > 0.
double GetPositiveNumber(const nlohmann::json& value, std::string_view field);
/// A number in [lo, hi].
double GetNumberIn(const nlohmann::json& value, std::string_view field, double lo, double hi);
/// A number in (0, hi].
double GetPositiveNumberAtMost(const nlohmann::json& value, std::string_view field, double hi);
/// An integer in [lo, hi].
long long GetInteger(const nlohmann::json& value, std::string_view field, long long lo, long long hi);
/// A string.
std::string GetString(const nlohmann::json& value, std::string_view field);
/// A boolean.
bool GetBool(const nlohmann::json& value, std::string_view field);

/// Optional-member variants: the default when absent or null (a null member is absent).
double GetNumberOr(const nlohmann::json& obj, std::string_view field, std::string_view key, double def);
double GetPositiveNumberOr(const nlohmann::json& obj, std::string_view field, std::string_view key,
                           double def);
double GetNumberInOr(const nlohmann::json& obj, std::string_view field, std::string_view key, double lo,
                    double hi, double def);
double GetPositiveNumberAtMostOr(const nlohmann::json& obj, std::string_view field, std::string_view key,
                                 double hi, double def);
long long GetIntegerOr(const nlohmann::json& obj, std::string_view field, std::string_view key,
                       long long lo, long long hi, long long def);
bool GetBoolOr(const nlohmann::json& obj, std::string_view field, std::string_view key, bool def);
std::optional<std::string> GetStringOpt(const nlohmann::json& obj, std::string_view field,
                                        std::string_view key);

}  // namespace imap::protocol
