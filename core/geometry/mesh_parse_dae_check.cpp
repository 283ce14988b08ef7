// The scan a COLLADA file passes before assimp reads it (mesh_assimp.h): assimp 5.2 trusts
// the counts a file declares and reads past its arrays when they lie (a float_array whose
// count is not a number, an accessor longer than its array), which crashes the process.

#include <fmt/format.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "core/geometry/mesh_assimp.h"

namespace imap::geometry::mesh_parse {
namespace {

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; }

/// One start tag: its name, attributes and the text that follows it up to the next tag.
struct Tag {
  std::string_view name;
  std::vector<std::pair<std::string_view, std::string_view>> attributes;
  std::string_view text;

  std::string_view Attribute(std::string_view key) const {
    for (const auto& [k, v] : attributes) {
      if (k == key) return v;
    }
    return {};
  }
  bool Has(std::string_view key) const {
    for (const auto& [k, v] : attributes) {
      if (k == key) return true;
    }
    return false;
  }
};

/// Whitespace-separated tokens in `text`.
std::uint64_t CountTokens(std::string_view text) {
  std::uint64_t n = 0;
  bool in = false;
  for (const char c : text) {
    const bool space = IsSpace(c);
    if (!space && !in) ++n;
    in = !space;
  }
  return n;
}

/// The start tags of `xml`, in order; nullopt-like empty result with `error` set when the
/// markup is malformed.
std::vector<Tag> StartTags(std::string_view xml, std::string& error) {
  std::vector<Tag> tags;
  std::size_t pos = 0;
  const auto fail = [&](std::size_t at) {
    error = fmt::format("file is corrupt (malformed XML near byte {})", at);
    return std::vector<Tag>{};
  };
  while ((pos = xml.find('<', pos)) != std::string_view::npos) {
    const std::string_view rest = xml.substr(pos);
    std::string_view close;
    if (rest.starts_with("<!--")) {
      close = "-->";
    } else if (rest.starts_with("<![CDATA[")) {
      close = "]]>";
    } else if (rest.starts_with("<?")) {
      close = "?>";
    } else if (rest.starts_with("<!") || rest.starts_with("</")) {
      close = ">";
    }
    if (!close.empty()) {
      const std::size_t end = xml.find(close, pos + 2);
      if (end == std::string_view::npos) return fail(pos);
      pos = end + close.size();
      continue;
    }
    Tag tag;
    std::size_t p = pos + 1;
    const std::size_t name_begin = p;
    while (p < xml.size() && !IsSpace(xml[p]) && xml[p] != '/' && xml[p] != '>') ++p;
    tag.name = xml.substr(name_begin, p - name_begin);
    if (tag.name.empty()) return fail(pos);
    for (;;) {
      while (p < xml.size() && IsSpace(xml[p])) ++p;
      if (p >= xml.size()) return fail(pos);
      if (xml[p] == '>') {
        ++p;
        break;
      }
      if (xml[p] == '/') {
        if (p + 1 >= xml.size() || xml[p + 1] != '>') return fail(p);
        p += 2;
        break;
      }
      const std::size_t key_begin = p;
      while (p < xml.size() && !IsSpace(xml[p]) && xml[p] != '=' && xml[p] != '>' && xml[p] != '/') ++p;
      const std::string_view key = xml.substr(key_begin, p - key_begin);
      while (p < xml.size() && IsSpace(xml[p])) ++p;
      if (key.empty() || p >= xml.size() || xml[p] != '=') return fail(p);
      ++p;
      while (p < xml.size() && IsSpace(xml[p])) ++p;
      if (p >= xml.size() || (xml[p] != '"' && xml[p] != '\'')) return fail(p);
      const char quote = xml[p++];
      const std::size_t value_end = xml.find(quote, p);
      if (value_end == std::string_view::npos) return fail(p);
      tag.attributes.emplace_back(key, xml.substr(p, value_end - p));
      p = value_end + 1;
    }
    const std::size_t next = xml.find('<', p);
    tag.text = xml.substr(p, (next == std::string_view::npos ? xml.size() : next) - p);
    tags.push_back(std::move(tag));
    pos = p;
  }
  return tags;
}

/// `value` as a count: 1 to 9 decimal digits.
bool ParseCount(std::string_view value, std::uint64_t& out) {
  if (value.empty() || value.size() > 9) return false;
  out = 0;
  for (const char c : value) {
    if (c < '0' || c > '9') return false;
    out = out * 10 + static_cast<std::uint64_t>(c - '0');
  }
  return true;
}

bool IsArray(std::string_view name) {
  return name == "float_array" || name == "int_array" || name == "Name_array" || name == "IDREF_array" ||
         name == "bool_array" || name == "SIDREF_array" || name == "token_array";
}

}  // namespace

void CheckColladaForAssimp(std::string_view xml, const ParseContext& ctx) {
  std::string error;
  const std::vector<Tag> tags = StartTags(xml, error);
  if (!error.empty()) Fail(ctx, error);
  if (tags.empty()) Fail(ctx, "file is corrupt or not a valid dae file (no XML elements)");
  // Every count, stride, offset and set attribute is a plain number.
  for (const Tag& t : tags) {
    for (const auto& [key, value] : t.attributes) {
      if (key == "count" || key == "stride" || key == "offset" || key == "set") {
        std::uint64_t n = 0;
        if (!ParseCount(value, n)) {
          Fail(ctx, fmt::format("file is corrupt (<{} {}=\"{}\"> is not a count)", t.name, key,
                                value.substr(0, 20)));
        }
      }
    }
  }
  // Index lists and numeric arrays hold numbers only (assimp's number reader does not move
  // past anything else and loops forever).
  for (const Tag& t : tags) {
    const bool indices = t.name == "p" || t.name == "vcount" || t.name == "h" || t.name == "int_array";
    const bool floats = t.name == "float_array";
    if (!indices && !floats) continue;
    std::size_t i = 0;
    while (i < t.text.size()) {
      while (i < t.text.size() && IsSpace(t.text[i])) ++i;
      const std::size_t b = i;
      while (i < t.text.size() && !IsSpace(t.text[i])) ++i;
      if (i == b) break;
      const std::string_view token = t.text.substr(b, i - b);
      double v = 0.0;
      long long k = 0;
      if (indices ? !ParseIntToken(token, k) || (k < 0 && t.name != "int_array") : !ParseFloatToken(token, v)) {
        Fail(ctx, fmt::format("file is corrupt (<{}> holds '{}', not a number)", t.name, token.substr(0, 20)));
      }
    }
  }
  // Arrays hold the values they declare; accessors stay inside their arrays.
  std::unordered_map<std::string_view, std::uint64_t> array_size;
  for (const Tag& t : tags) {
    if (!IsArray(t.name)) continue;
    std::uint64_t count = 0;
    if (!ParseCount(t.Attribute("count"), count)) Fail(ctx, fmt::format("file is corrupt (<{}> has no count)", t.name));
    if (CountTokens(t.text) < count) {
      Fail(ctx, fmt::format("file is truncated or corrupt (<{} count=\"{}\"> holds fewer values)", t.name, count));
    }
    if (t.Has("id")) array_size[t.Attribute("id")] = count;
  }
  for (const Tag& t : tags) {
    if (t.name != "accessor") continue;
    std::uint64_t count = 0;
    std::uint64_t stride = 1;
    std::uint64_t offset = 0;
    if (!ParseCount(t.Attribute("count"), count)) Fail(ctx, "file is corrupt (<accessor> has no count)");
    if (t.Has("stride")) ParseCount(t.Attribute("stride"), stride);
    if (t.Has("offset")) ParseCount(t.Attribute("offset"), offset);
    std::string_view source = t.Attribute("source");
    if (!source.starts_with("#")) Fail(ctx, "file is corrupt (<accessor> source is not a local #id)");
    source.remove_prefix(1);
    const auto it = array_size.find(source);
    if (it == array_size.end()) {
      Fail(ctx, fmt::format("file is corrupt (<accessor> source '#{}' is not an array)", source.substr(0, 40)));
    }
    if (count > 0 && (stride == 0 || offset + count * stride > it->second)) {
      Fail(ctx, fmt::format("file is corrupt (<accessor> of {} x {} reads past array '#{}' of {} values)", count,
                            stride, source.substr(0, 40), it->second));
    }
  }
}

}  // namespace imap::geometry::mesh_parse
