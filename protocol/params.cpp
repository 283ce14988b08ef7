#include "protocol/params.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <vector>

namespace imap::protocol {
namespace {
const nlohmann::json kEmptyObject = nlohmann::json::object();

std::string Shown(const nlohmann::json& got) {
  std::string s = got.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  if (s.size() > 80) s = s.substr(0, 77) + "...";
  return s;
}

// A number as "%g" prints it: 10000, 1e-06, 3.14159.
std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// At most 64 bytes of a member name, cut on a UTF-8 character boundary.
std::string ShownKey(std::string_view key) {
  constexpr std::size_t kMax = 64;
  if (key.size() <= kMax) return std::string(key);
  std::size_t end = kMax;
  while (end > 0 && (static_cast<unsigned char>(key[end]) & 0xC0) == 0x80) --end;
  return std::string(key.substr(0, end)) + "...";
}

char Lower(char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); }

bool LastComponentIsParams(std::string_view field) {
  const std::size_t dot = field.rfind('.');
  return (dot == std::string_view::npos ? field : field.substr(dot + 1)) == "params";
}
}  // namespace

std::size_t EditDistance(std::string_view a, std::string_view b) {
  // Optimal string alignment over three rows: d[i][j] for prefixes a[0..i), b[0..j).
  const std::size_t n = b.size();
  std::vector<std::size_t> before(n + 1), prev(n + 1), cur(n + 1);
  for (std::size_t j = 0; j <= n; ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= n; ++j) {
      const std::size_t cost = Lower(a[i - 1]) == Lower(b[j - 1]) ? 0 : 1;
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + cost});
      if (i > 1 && j > 1 && Lower(a[i - 1]) == Lower(b[j - 2]) && Lower(a[i - 2]) == Lower(b[j - 1]))
        cur[j] = std::min(cur[j], before[j - 2] + 1);
    }
    std::swap(before, prev);
    std::swap(prev, cur);
  }
  return prev[n];
}

std::optional<std::string_view> ClosestName(std::string_view name, std::span<const std::string_view> known) {
  std::optional<std::string_view> best;
  std::size_t best_d = 0;
  for (const std::string_view k : known) {
    const std::size_t limit = std::max<std::size_t>(2, k.size() / 3);
    // The distance is at least the length difference: long names skip the quadratic pass.
    const std::size_t diff = name.size() > k.size() ? name.size() - k.size() : k.size() - name.size();
    if (diff > limit) continue;
    const std::size_t d = EditDistance(name, k);
    if (d > limit || d >= name.size() || d >= k.size()) continue;
    if (!best || d < best_d) {
      best = k;
      best_d = d;
    }
  }
  return best;
}

void CheckMembers(const nlohmann::json& obj, std::string_view field, std::span<const std::string_view> known,
                  std::string_view owner) {
  if (!obj.is_object()) return;
  for (const auto& [key, value] : obj.items()) {
    if (std::find(known.begin(), known.end(), std::string_view(key)) != known.end()) continue;
    std::string msg(field);
    msg += '.';
    msg += ShownKey(key);
    msg += LastComponentIsParams(field) ? " is not a parameter of " : " is not a member of ";
    msg += owner.empty() ? field : owner;
    if (const auto close = ClosestName(key, known)) {
      msg += "; did you mean ";
      msg += *close;
      msg += '?';
    } else if (known.size() == 0) {
      msg += " (it takes none)";
    } else {
      msg += " (known: ";
      for (std::size_t i = 0; i < known.size(); ++i) {
        if (i > 0) msg += ", ";
        msg += known[i];
      }
      msg += ')';
    }
    throw ParamError(msg);
  }
}

void CheckMembers(const nlohmann::json& obj, std::string_view field, std::initializer_list<std::string_view> known,
                  std::string_view owner) {
  CheckMembers(obj, field, std::span<const std::string_view>(known.begin(), known.size()), owner);
}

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

double GetNumberIn(const nlohmann::json& value, std::string_view field, double lo, double hi) {
  if (!value.is_number() || !std::isfinite(value.get<double>()) || value.get<double>() < lo ||
      value.get<double>() > hi)
    ThrowParamError(field, "must be a number in [" + Num(lo) + ", " + Num(hi) + "]", value);
  return value.get<double>();
}

double GetPositiveNumberAtMost(const nlohmann::json& value, std::string_view field, double hi) {
  if (!value.is_number() || !std::isfinite(value.get<double>()) || value.get<double>() <= 0.0 ||
      value.get<double>() > hi)
    ThrowParamError(field, "must be a number in (0, " + Num(hi) + "]", value);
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

double GetNumberInOr(const nlohmann::json& obj, std::string_view field, std::string_view key, double lo,
                    double hi, double def) {
  const nlohmann::json* m = FindMember(obj, key);
  return m ? GetNumberIn(*m, JoinField(field, key), lo, hi) : def;
}

double GetPositiveNumberAtMostOr(const nlohmann::json& obj, std::string_view field, std::string_view key,
                                 double hi, double def) {
  const nlohmann::json* m = FindMember(obj, key);
  return m ? GetPositiveNumberAtMost(*m, JoinField(field, key), hi) : def;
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
