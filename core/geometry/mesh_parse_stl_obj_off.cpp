// Parsers for STL (binary and ASCII), Wavefront OBJ and OFF (mesh_parse.h).

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <climits>
#include <cstdint>
#include <cstring>

#include "core/geometry/mesh_parse.h"

namespace imap::geometry::mesh_parse {
namespace {

bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

bool EqualsNoCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) == std::tolower(static_cast<unsigned char>(y));
         });
}

/// Whitespace-separated tokens of a text, optionally skipping comments from `comment` to
/// the end of the line; counts lines for messages.
class TextCursor {
 public:
  explicit TextCursor(std::string_view text, char comment = '\0') : s_(text), comment_(comment) {}

  /// The next token on any line; empty at the end of the text.
  std::string_view Next() {
    for (;;) {
      while (pos_ < s_.size() && (IsBlank(s_[pos_]) || s_[pos_] == '\n')) {
        if (s_[pos_] == '\n') ++line_;
        ++pos_;
      }
      if (comment_ != '\0' && pos_ < s_.size() && s_[pos_] == comment_) {
        SkipLine();
        continue;
      }
      break;
    }
    const std::size_t begin = pos_;
    while (pos_ < s_.size() && !IsBlank(s_[pos_]) && s_[pos_] != '\n' &&
           (comment_ == '\0' || s_[pos_] != comment_)) {
      ++pos_;
    }
    return s_.substr(begin, pos_ - begin);
  }

  /// Moves past the next newline (or to the end).
  void SkipLine() {
    const std::size_t e = s_.find('\n', pos_);
    if (e == std::string_view::npos) {
      pos_ = s_.size();
    } else {
      pos_ = e + 1;
      ++line_;
    }
  }

  std::size_t remaining() const { return s_.size() - pos_; }
  /// 1-based line of the cursor.
  std::size_t line() const { return line_ + 1; }

 private:
  std::string_view s_;
  char comment_;
  std::size_t pos_ = 0;
  std::size_t line_ = 0;
};

/// Tokens of one line.
class LineTokens {
 public:
  explicit LineTokens(std::string_view line) : s_(line) {}
  std::string_view Next() {
    while (pos_ < s_.size() && IsBlank(s_[pos_])) ++pos_;
    const std::size_t begin = pos_;
    while (pos_ < s_.size() && !IsBlank(s_[pos_])) ++pos_;
    return s_.substr(begin, pos_ - begin);
  }

 private:
  std::string_view s_;
  std::size_t pos_ = 0;
};

template <typename T>
T LoadLittle(const char* p) {
  T v;
  std::memcpy(&v, p, sizeof(T));  // hosts are little endian (mesh_io.cpp asserts it)
  return v;
}

void ParseBinaryStl(std::string_view data, MeshBuilder& b) {
  const ParseContext& ctx = b.ctx();
  if (data.size() < 84) {
    Fail(ctx, fmt::format("file is truncated or corrupt (not an ASCII STL, and {} bytes are too few "
                          "for a binary STL's 84-byte header)",
                          data.size()));
  }
  const std::uint32_t count = LoadLittle<std::uint32_t>(data.data() + 80);
  const std::size_t fit = (data.size() - 84) / 50;
  if (count > fit) {
    Fail(ctx, fmt::format("file is truncated (binary STL declares {} triangles, its {} bytes hold {})",
                          count, data.size(), fit));
  }
  b.ReserveSoup(count);
  for (std::uint32_t f = 0; f < count; ++f) {
    const char* p = data.data() + 84 + 50 * static_cast<std::size_t>(f) + 12;  // after the normal
    Eigen::Vector3d c[3];
    for (int k = 0; k < 3; ++k) {
      for (int i = 0; i < 3; ++i) c[k][i] = LoadLittle<float>(p + 12 * k + 4 * i);
    }
    b.AddSoupTriangle(c[0], c[1], c[2]);
  }
}

void ParseAsciiStl(std::string_view data, MeshBuilder& b) {
  const ParseContext& ctx = b.ctx();
  TextCursor cur(data);
  Eigen::Vector3d c[3];
  int corners = 0;
  long long facet = 0;
  for (std::string_view tok = cur.Next(); !tok.empty(); tok = cur.Next()) {
    if (EqualsNoCase(tok, "vertex")) {
      if (corners == 3) Fail(ctx, fmt::format("facet {} has more than 3 vertices (line {})", facet, cur.line()));
      for (int i = 0; i < 3; ++i) {
        const std::string_view t = cur.Next();
        if (t.empty()) Fail(ctx, fmt::format("file is truncated (line {}: vertex has {} of 3 coordinates)", cur.line(), i));
        if (!ParseFloatToken(t, c[corners][i])) {
          Fail(ctx, fmt::format("file is corrupt (line {}: a vertex coordinate is not a number)", cur.line()));
        }
      }
      if (++corners == 3) b.AddSoupTriangle(c[0], c[1], c[2]);
      b.Tick();
    } else if (EqualsNoCase(tok, "facet") || EqualsNoCase(tok, "endfacet")) {
      if (corners != 0 && corners != 3) {
        Fail(ctx, fmt::format("facet {} has {} vertices, not 3 (line {})", facet, corners, cur.line()));
      }
      if (corners == 3 || EqualsNoCase(tok, "facet")) ++facet;
      corners = 0;
    }
    // Everything else (solid names, normals, outer loop, endloop, endsolid) is not geometry.
  }
  if (corners != 0 && corners != 3) {
    Fail(ctx, fmt::format("file is truncated (facet {} ends after {} vertices)", facet, corners));
  }
}

}  // namespace

void ParseStl(std::string_view data, MeshBuilder& b) {
  // Binary when the size matches the declared count exactly (many binary files start their
  // header with "solid"); otherwise ASCII when it starts with "solid" and its first bytes
  // hold no NUL, which a binary count or float almost always has.
  if (data.size() >= 84 && 84 + 50 * static_cast<std::uint64_t>(LoadLittle<std::uint32_t>(data.data() + 80)) == data.size()) {
    ParseBinaryStl(data, b);
    return;
  }
  std::size_t p = 0;
  while (p < data.size() && (IsBlank(data[p]) || data[p] == '\n')) ++p;
  const bool solid = data.size() - p >= 5 && EqualsNoCase(data.substr(p, 5), "solid");
  const bool has_nul = data.substr(0, 512).find('\0') != std::string_view::npos;
  if (solid && !has_nul) {
    ParseAsciiStl(data, b);
  } else {
    ParseBinaryStl(data, b);
  }
}

void ParseObj(std::string_view data, MeshBuilder& b) {
  const ParseContext& ctx = b.ctx();
  std::vector<int> corners;
  std::size_t pos = 0;
  long long line = 0;
  while (pos < data.size()) {
    const std::size_t eol = data.find('\n', pos);
    const std::size_t end = eol == std::string_view::npos ? data.size() : eol;
    LineTokens tokens(data.substr(pos, end - pos));
    pos = end + 1;
    ++line;
    b.Tick();
    const std::string_view keyword = tokens.Next();
    if (keyword == "v") {
      Eigen::Vector3d p;
      for (int i = 0; i < 3; ++i) {
        const std::string_view t = tokens.Next();
        if (t.empty() || !ParseFloatToken(t, p[i])) {
          Fail(ctx, fmt::format("file is corrupt (line {}: a vertex needs 3 numeric coordinates)", line));
        }
      }
      b.AddVertex(p);
    } else if (keyword == "f") {
      corners.clear();
      for (std::string_view t = tokens.Next(); !t.empty() && t.front() != '#'; t = tokens.Next()) {
        long long i = 0;
        if (!ParseIntToken(t.substr(0, t.find('/')), i)) {
          Fail(ctx, fmt::format("file is corrupt (line {}: a face corner is not a vertex index)", line));
        }
        // 1-based; negative counts back from the last vertex read so far.
        const long long v = i > 0 ? i - 1 : i + b.num_vertices();
        if (i == 0 || v < 0 || v > INT_MAX) {
          Fail(ctx, fmt::format("file is corrupt (line {}: face vertex index {} is out of range)", line, i));
        }
        corners.push_back(static_cast<int>(v));
      }
      b.AddPolygon(corners);
    } else if (keyword == "l" || keyword == "p") {
      b.SkipPrimitive();
    }
    // Everything else (vt, vn, g, o, s, usemtl, mtllib, comments) is ignored: no material
    // file is ever opened.
  }
}

void ParseOff(std::string_view data, MeshBuilder& b) {
  const ParseContext& ctx = b.ctx();
  TextCursor cur(data, '#');
  const std::string_view header = cur.Next();
  // [ST][C][N][4][n]OFF (Princeton / Geomview OFF); only 3-D ASCII is supported.
  if (header.size() < 3 || !EqualsNoCase(header.substr(header.size() - 3), "off")) {
    Fail(ctx, "file is corrupt or not a valid off file (does not start with an OFF header)");
  }
  for (const char c : header.substr(0, header.size() - 3)) {
    if (c == '4' || c == 'n') Fail(ctx, "OFF with other than 3-D vertices (4OFF, nOFF) is not supported");
    if (std::string_view("STCN").find(c) == std::string_view::npos) {
      Fail(ctx, "file is corrupt or not a valid off file (unknown OFF header prefix)");
    }
  }
  long long counts[2] = {0, 0};
  for (long long& n : counts) {
    const std::string_view t = cur.Next();
    if (EqualsNoCase(t, "binary")) Fail(ctx, "binary OFF is not supported");
    if (t.empty()) Fail(ctx, "file is truncated (OFF header has no vertex and face counts)");
    if (!ParseIntToken(t, n) || n < 0) Fail(ctx, "file is corrupt (OFF vertex or face count is not a count)");
  }
  cur.SkipLine();  // the edge count and anything else on the counts line
  const long long nv = counts[0];
  const long long nf = counts[1];
  // Every vertex takes at least 6 bytes ("0 0 0\n"), every face 2 ("0\n").
  b.ExpectVertices(nv, false);
  b.ExpectTriangles(nf, false);
  if (nv > static_cast<long long>(cur.remaining() / 6) + 1 ||
      nf > static_cast<long long>(cur.remaining() / 2) + 1) {
    Fail(ctx, fmt::format("file is truncated (declares {} vertices and {} faces, {} bytes follow)", nv, nf,
                          cur.remaining()));
  }
  b.ExpectVertices(nv, true);
  for (long long v = 0; v < nv; ++v) {
    Eigen::Vector3d p;
    for (int i = 0; i < 3; ++i) {
      const std::string_view t = cur.Next();
      if (t.empty()) Fail(ctx, fmt::format("file is truncated (vertex {} of {} is missing)", v, nv));
      if (!ParseFloatToken(t, p[i])) {
        Fail(ctx, fmt::format("file is corrupt (line {}: a coordinate of vertex {} is not a number)", cur.line(), v));
      }
    }
    cur.SkipLine();  // normals, colours, texture coordinates
    b.AddVertex(p);
  }
  std::vector<int> corners;
  for (long long f = 0; f < nf; ++f) {
    const std::string_view t = cur.Next();
    if (t.empty()) Fail(ctx, fmt::format("file is truncated (face {} of {} is missing)", f, nf));
    long long k = 0;
    if (!ParseIntToken(t, k) || k < 0 || k > static_cast<long long>(cur.remaining() / 2) + 1) {
      Fail(ctx, fmt::format("file is corrupt (line {}: face {} has a bad corner count)", cur.line(), f));
    }
    corners.clear();
    for (long long c = 0; c < k; ++c) {
      const std::string_view ti = cur.Next();
      long long i = 0;
      if (ti.empty()) Fail(ctx, fmt::format("file is truncated (face {} of {} is incomplete)", f, nf));
      if (!ParseIntToken(ti, i) || i < 0 || i >= nv) {
        Fail(ctx, fmt::format("file is corrupt (line {}: face {} has a vertex index outside [0, {}))", cur.line(),
                              f, nv));
      }
      corners.push_back(static_cast<int>(i));
    }
    cur.SkipLine();  // face colour
    b.AddPolygon(corners);
  }
}

}  // namespace imap::geometry::mesh_parse
