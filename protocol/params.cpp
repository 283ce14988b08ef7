#include "protocol/params.h"

#include <cmath>

namespace imap::protocol {
namespace {
const nlohmann::json kEmptyObject = nlohmann::json::object();

std::string Shown(const nlohmann::json& got) {
  std::string s = got.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (s.size() > 80) s = s.substr(0, 77) + "...";
  return s;
}
}  // namespace

void ThrowParamError(std::string_view field, std::string_view requirement, const nlohmann::json& got) {
  std::string msg(field);
  msg += ' ';
  msg += requirement;
  msg += ", got ";
  msg += Shown(got);
  throw ParamError(msg);
}

const nlohmann::json& RequireObject(const nlohmann::json& value, std::string_view field) {
  if (value.is_null()) return kEmptyObject;
  if (!value.is_object()) ThrowParamError(field, "must be an object", value);
  return value;
}

std::string JoinField(std::string_view field, std::string_view key) {
  std::string s(field);
  s += '.';
  s += key;
  return s;
}

std::string IndexField(std::string_view field, std::size_t index) {
  std::string s(field);
  s += '[';
  s += std::to_string(index);
  s += ']';
  return s;
}

const nlohmann::json* FindMember(const nlohmann::json& obj, std::string_view key) {
  if (!obj.is_object()) return nullptr;
  const auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) return nullptr;
  return &*it;
}

const nlohmann::json& RequireMember(const nlohmann::json& obj, std::string_view field, std::string_view key) {
  const nlohmann::json* m = FindMember(obj, key);
  if (!m) throw ParamError(JoinField(field, key) + " is required");
  return *m;
}

double GetNumber(const nlohmann::json& value, std::string_view field) {
  if (!value.is_number() || !std::isfinite(value.get<double>()))
    ThrowParamError(field, "must be a finite number", value);
  return value.get<double>();
}

double GetPositiveNumber(const nlohmann::json& value, std::string_view field) {
  if (!value.is_number() || !std::isfinite(value.get<double>()) || value.get<double>() <= 0.0)
    ThrowParamError(field, "must be a positive number", value);
  return value.get<double>();
}

long long GetInteger(const nlohmann::json& value, std::string_view field, long long lo, long long hi) {
  bool ok = value.is_number_integer() || value.is_number_unsigned();
  long long v = 0;
  if (ok && value.is_number_unsigned() &&
      value.get<unsigned long long>() > static_cast<unsigned long long>(hi))
    ok = false;
  if (ok) v = value.get<long long>();
  if (!ok || v < lo || v > hi)
    ThrowParamError(field, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]",
                    value);
  return v;
}

std::string GetString(const nlohmann::json& value, std::string_view field) {
  if (!value.is_string()) ThrowParamError(field, "must be a string", value);
  return value.get<std::string>();
}

bool GetBool(const nlohmann::json& value, std::string_view field) {
  if (!value.is_boolean()) ThrowParamError(field, "must be a boolean", value);
  return value.get<bool>();
}

double GetNumberOr(const nlohmann::json& obj, std::string_view field, std::string_view key, double def) {
  const nlohmann::json* m = FindMember(obj, key);
  return m ? GetNumber(*m, JoinField(field, key)) : def;
}

double GetPositiveNumberOr(const nlohmann::json& obj, std::string_view field, std::string_view key,
                           double def) {
  const nlohmann::json* m = FindMember(obj, key);
  return m ? GetPositiveNumber(*m, JoinField(field, key)) : def;
}

long long GetIntegerOr(const nlohmann::json& obj, std::string_view field, std::string_view key,
                       long long lo, long long hi, long long def) {
  const nlohmann::json* m = FindMember(obj, key);
  return m ? GetInteger(*m, JoinField(field, key), lo, hi) : def;
}

bool GetBoolOr(const nlohmann::json& obj, std::string_view field, std::string_view key, bool def) {
  const nlohmann::json* m = FindMember(obj, key);
  return m ? GetBool(*m, JoinField(field, key)) : def;
}

std::optional<std::string> GetStringOpt(const nlohmann::json& obj, std::string_view field,
                                        std::string_view key) {
  const nlohmann::json* m = FindMember(obj, key);
  if (!m) return std::nullopt;
  return GetString(*m, JoinField(field, key));
}

}  // namespace imap::protocol
