// PLY parser (mesh_parse.h): ascii, binary_little_endian and binary_big_endian, any
// element and property layout (Turk 1994, "The PLY Polygon File Format"). Positions come
// from the x, y, z properties of element "vertex", faces from the list property
// "vertex_indices" (or "vertex_index") of element "face"; every other element is skipped.

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <climits>
#include <cstdint>
#include <cstring>
#include <limits>
#include <optional>

#include "core/geometry/mesh_parse.h"

namespace imap::geometry::mesh_parse {
namespace {

/// Bytes searched for the end of the header.
constexpr std::size_t kHeaderLimit = 1 << 20;

enum class Type { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

std::optional<Type> TypeFromName(std::string_view n) {
  if (n == "char" || n == "int8") return Type::kInt8;
  if (n == "uchar" || n == "uint8") return Type::kUint8;
  if (n == "short" || n == "int16") return Type::kInt16;
  if (n == "ushort" || n == "uint16") return Type::kUint16;
  if (n == "int" || n == "int32") return Type::kInt32;
  if (n == "uint" || n == "uint32") return Type::kUint32;
  if (n == "float" || n == "float32") return Type::kFloat32;
  if (n == "double" || n == "float64") return Type::kFloat64;
  return std::nullopt;
}

std::size_t SizeOf(Type t) {
  switch (t) {
    case Type::kInt8:
    case Type::kUint8: return 1;
    case Type::kInt16:
    case Type::kUint16: return 2;
    case Type::kInt32:
    case Type::kUint32:
    case Type::kFloat32: return 4;
    case Type::kFloat64: return 8;
  }
  return 8;
}

bool IsFloat(Type t) { return t == Type::kFloat32 || t == Type::kFloat64; }

/// What a property is used for.
enum class Role { kSkip, kX, kY, kZ, kFaceList };

struct Property {
  std::string name;
  Type type = Type::kFloat32;        ///< value type; of the items for a list
  std::optional<Type> count_type;    ///< set for a list
  Role role = Role::kSkip;
};

struct Element {
  std::string name;
  long long count = 0;
  std::vector<Property> properties;
  /// Fewest bytes one instance takes (binary), or fewest tokens (ascii).
  std::uint64_t min_size = 0;
};

enum class Encoding { kAscii, kLittle, kBig };

struct Header {
  Encoding encoding = Encoding::kAscii;
  std::vector<Element> elements;
  std::size_t body = 0;  ///< offset of the first byte after end_header's line
};

std::vector<std::string_view> Split(std::string_view line) {
  std::vector<std::string_view> out;
  std::size_t p = 0;
  while (p < line.size()) {
    while (p < line.size() && (line[p] == ' ' || line[p] == '\t')) ++p;
    const std::size_t b = p;
    while (p < line.size() && line[p] != ' ' && line[p] != '\t') ++p;
    if (p > b) out.push_back(line.substr(b, p - b));
  }
  return out;
}

Header ParseHeader(std::string_view data, const ParseContext& ctx) {
  Header h;
  const std::string_view head = data.substr(0, kHeaderLimit);
  std::size_t pos = 0;
  bool first = true;
  bool have_format = false;
  for (;;) {
    const std::size_t eol = head.find('\n', pos);
    if (eol == std::string_view::npos) {
      Fail(ctx, first ? "file is corrupt or not a valid ply file (does not start with 'ply')"
                      : "file is truncated or corrupt (PLY header has no end_header line)");
    }
    std::string_view line = head.substr(pos, eol - pos);
    pos = eol + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (first) {
      if (line != "ply") Fail(ctx, "file is corrupt or not a valid ply file (does not start with 'ply')");
      first = false;
      continue;
    }
    const std::vector<std::string_view> w = Split(line);
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") break;
    if (w[0] == "format") {
      if (w.size() < 3 || w[2] != "1.0") Fail(ctx, "file is corrupt (PLY format line is not 'format <encoding> 1.0')");
      if (w[1] == "ascii") {
        h.encoding = Encoding::kAscii;
      } else if (w[1] == "binary_little_endian") {
        h.encoding = Encoding::kLittle;
      } else if (w[1] == "binary_big_endian") {
        h.encoding = Encoding::kBig;
      } else {
        Fail(ctx, "file is corrupt (unknown PLY encoding)");
      }
      have_format = true;
    } else if (w[0] == "element") {
      long long count = 0;
      if (w.size() != 3 || !ParseIntToken(w[2], count) || count < 0) {
        Fail(ctx, "file is corrupt (PLY element line is not 'element <name> <count>')");
      }
      h.elements.push_back(Element{std::string(w[1]), count, {}, 0});
    } else if (w[0] == "property") {
      if (h.elements.empty()) Fail(ctx, "file is corrupt (PLY property before any element)");
      Property p;
      if (w.size() == 5 && w[1] == "list") {
        const std::optional<Type> ct = TypeFromName(w[2]);
        const std::optional<Type> it = TypeFromName(w[3]);
        if (!ct || !it) Fail(ctx, "file is corrupt (unknown PLY list property type)");
        if (IsFloat(*ct)) Fail(ctx, "file is corrupt (PLY list count type must be an integer type)");
        p.count_type = ct;
        p.type = *it;
        p.name = std::string(w[4]);
      } else if (w.size() == 3) {
        const std::optional<Type> t = TypeFromName(w[1]);
        if (!t) Fail(ctx, "file is corrupt (unknown PLY property type)");
        p.type = *t;
        p.name = std::string(w[2]);
      } else {
        Fail(ctx, "file is corrupt (PLY property line is not 'property <type> <name>')");
      }
      h.elements.back().properties.push_back(std::move(p));
    } else {
      Fail(ctx, "file is corrupt (unknown PLY header line)");
    }
  }
  if (!have_format) Fail(ctx, "file is corrupt (PLY header has no format line)");
  h.body = pos;
  return h;
}

/// Reads values of the body, bounds-checked.
class BodyReader {
 public:
  BodyReader(std::string_view body, Encoding enc, const ParseContext& ctx) : s_(body), enc_(enc), ctx_(ctx) {}

  std::size_t remaining() const { return s_.size() - pos_; }

  /// The next value as a double (a number that is not an integer or out of range for an
  /// integer type is refused in ascii).
  double Number(Type t) {
    if (enc_ == Encoding::kAscii) {
      const std::string_view tok = Token();
      double v = 0.0;
      if (!IsFloat(t)) {
        long long i = 0;
        if (!ParseIntToken(tok, i)) Fail(ctx_, "file is corrupt (a PLY integer value is not an integer)");
        return static_cast<double>(i);
      }
      if (!ParseFloatToken(tok, v)) Fail(ctx_, "file is corrupt (a PLY value is not a number)");
      return v;
    }
    return Binary(t);
  }

  /// The next value of an integer type as an integer.
  long long Integer(Type t) {
    if (enc_ == Encoding::kAscii) {
      long long i = 0;
      if (!ParseIntToken(Token(), i)) Fail(ctx_, "file is corrupt (a PLY list count or index is not an integer)");
      return i;
    }
    return static_cast<long long>(Binary(t));
  }

  /// Skips `n` values of type t.
  void Skip(Type t, long long n) {
    if (enc_ == Encoding::kAscii) {
      for (long long k = 0; k < n; ++k) Token();
      return;
    }
    const std::uint64_t bytes = static_cast<std::uint64_t>(n) * SizeOf(t);
    if (bytes > remaining()) Truncated();
    pos_ += static_cast<std::size_t>(bytes);
  }

  [[noreturn]] void Truncated() const { Fail(ctx_, "file is truncated (PLY data ends before its elements do)"); }

 private:
  std::string_view Token() {
    while (pos_ < s_.size() && IsSpace(s_[pos_])) ++pos_;
    const std::size_t b = pos_;
    while (pos_ < s_.size() && !IsSpace(s_[pos_])) ++pos_;
    if (pos_ == b) Truncated();
    return s_.substr(b, pos_ - b);
  }
  static bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v'; }

  template <typename T>
  T Load() {
    if (remaining() < sizeof(T)) Truncated();
    std::array<char, sizeof(T)> b;
    std::memcpy(b.data(), s_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    if ((enc_ == Encoding::kBig) == (std::endian::native == std::endian::little)) std::reverse(b.begin(), b.end());
    return std::bit_cast<T>(b);
  }

  double Binary(Type t) {
    switch (t) {
      case Type::kInt8: return Load<std::int8_t>();
      case Type::kUint8: return Load<std::uint8_t>();
      case Type::kInt16: return Load<std::int16_t>();
      case Type::kUint16: return Load<std::uint16_t>();
      case Type::kInt32: return Load<std::int32_t>();
      case Type::kUint32: return Load<std::uint32_t>();
      case Type::kFloat32: return Load<float>();
      case Type::kFloat64: return Load<double>();
    }
    return 0.0;
  }

  std::string_view s_;
  Encoding enc_;
  const ParseContext& ctx_;
  std::size_t pos_ = 0;
};

}  // namespace

void ParsePly(std::string_view data, MeshBuilder& b) {
  const ParseContext& ctx = b.ctx();
  Header h = ParseHeader(data, ctx);
  const bool ascii = h.encoding == Encoding::kAscii;

  // Roles, and the fewest bytes (binary) or tokens (ascii) each element instance takes.
  const Element* vertex = nullptr;
  const Element* face = nullptr;
  for (Element& e : h.elements) {
    const bool is_vertex = e.name == "vertex" && vertex == nullptr;
    const bool is_face = e.name == "face" && face == nullptr;
    for (Property& p : e.properties) {
      if (is_vertex && !p.count_type) {
        if (p.name == "x") p.role = Role::kX;
        if (p.name == "y") p.role = Role::kY;
        if (p.name == "z") p.role = Role::kZ;
      }
      if (is_face && p.count_type && (p.name == "vertex_indices" || p.name == "vertex_index")) {
        if (IsFloat(p.type)) Fail(ctx, "file is corrupt (PLY face indices must be of an integer type)");
        p.role = Role::kFaceList;
      }
      e.min_size += ascii ? 1 : SizeOf(p.count_type ? *p.count_type : p.type);
    }
    if (is_vertex) {
      int found = 0;
      for (const Property& p : e.properties) found |= p.role == Role::kX ? 1 : p.role == Role::kY ? 2 : p.role == Role::kZ ? 4 : 0;
      if (found != 7) Fail(ctx, "file is corrupt (PLY vertex element lacks an x, y or z property)");
      vertex = &e;
    }
    if (is_face) {
      if (std::none_of(e.properties.begin(), e.properties.end(), [](const Property& p) { return p.role == Role::kFaceList; })) {
        Fail(ctx, "file is corrupt (PLY face element has no vertex_indices list)");
      }
      face = &e;
    }
  }
  if (vertex == nullptr) Fail(ctx, "file is corrupt (PLY file has no vertex element)");

  // Declared counts against the limits and the bytes present, before any allocation: an
  // ascii token takes at least 2 bytes (one and a separator), the last one 1.
  const std::uint64_t body_bytes = data.size() - std::min(h.body, data.size());
  const std::uint64_t budget = ascii ? body_bytes / 2 + 1 : body_bytes;
  std::uint64_t need = 0;
  for (const Element& e : h.elements) {
    if (e.min_size == 0) continue;
    const std::uint64_t count = static_cast<std::uint64_t>(e.count);
    if (count > budget / e.min_size || need + count * e.min_size > budget) {
      Fail(ctx, fmt::format("file is truncated (PLY declares {} '{}' elements, the {} bytes after the header "
                            "cannot hold them)",
                            e.count, e.name, body_bytes));
    }
    need += count * e.min_size;
  }
  b.ExpectVertices(vertex->count, true);
  if (face != nullptr) b.ExpectTriangles(face->count, false);

  BodyReader r(data.substr(std::min(h.body, data.size())), h.encoding, ctx);
  std::vector<int> corners;
  const long long nv = vertex->count;
  for (const Element& e : h.elements) {
    if (e.min_size == 0) continue;  // an element without properties holds no data
    for (long long k = 0; k < e.count; ++k) {
      b.Tick();
      Eigen::Vector3d p = Eigen::Vector3d::Zero();
      for (const Property& prop : e.properties) {
        if (prop.count_type) {
          const long long n = r.Integer(*prop.count_type);
          if (n < 0) Fail(ctx, fmt::format("file is corrupt (PLY '{}' {} has a negative list length)", e.name, k));
          const std::uint64_t item = ascii ? 2 : SizeOf(prop.type);
          if (static_cast<std::uint64_t>(n) > r.remaining() / item + 1) r.Truncated();
          if (prop.role != Role::kFaceList) {
            r.Skip(prop.type, n);
            continue;
          }
          corners.clear();
          for (long long c = 0; c < n; ++c) {
            const long long i = r.Integer(prop.type);
            if (i < 0 || i >= nv) {
              Fail(ctx, fmt::format("file is corrupt (PLY face {} has vertex index {} outside [0, {}))", k, i, nv));
            }
            corners.push_back(static_cast<int>(i));
          }
          b.AddPolygon(corners);
        } else if (prop.role == Role::kSkip) {
          r.Skip(prop.type, 1);
        } else {
          p[prop.role == Role::kX ? 0 : prop.role == Role::kY ? 1 : 2] = ToFloat32(r.Number(prop.type));
        }
      }
      if (&e == vertex) b.AddVertex(p);
    }
  }
}

}  // namespace imap::geometry::mesh_parse
