#include "core/geometry/shapes.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <numbers>
#include <utility>

#include "core/common/check.h"

namespace imap::geometry {
namespace {

constexpr double kPi = std::numbers::pi;
// Target handle-tube radius of the mug as a fraction of its height.
constexpr double kMugTubeFraction = 0.06;

// Appends vertices and triangles; a quad (a, b, c, d), counter-clockwise seen
// from outside, becomes (a, b, c) and (a, c, d).
struct Builder {
  Mesh mesh;
  int Vertex(const Eigen::Vector3d& p) {
    mesh.vertices.push_back(p);
    return mesh.num_vertices() - 1;
  }
  void Tri(int a, int b, int c) { mesh.triangles.emplace_back(a, b, c); }
  void Quad(int a, int b, int c, int d) {
    Tri(a, b, c);
    Tri(a, c, d);
  }
};

void CheckPositive(double value, const char* name) {
  IMAP_CHECK_ARG(std::isfinite(value) && value > 0.0,
                 fmt::format("{} must be finite and > 0 [m], got {}", name, value));
}

void CheckSegments(int segments, int min, const char* name) {
  IMAP_CHECK_ARG(segments >= min, fmt::format("{} must be >= {}, got {}", name, min, segments));
}

// Angle of column i of `segments`; column 0 lies exactly on +X.
Eigen::Vector2d Column(int i, int segments) {
  const double u = 2.0 * kPi * i / segments;
  return {std::cos(u), std::sin(u)};
}

// A solid of revolution whose vertex indices are known: the bottom pole is
// vertex 0, profile point p (1 .. n-2) on column i is 1 + (p-1) * segments + i,
// the top pole is last. `skip(p, i)` drops the quad between profile points p
// and p+1 (1 <= p <= n-3) and columns i, i+1 — used to cut windows.
struct Revolution {
  int segments = 0;
  int num_profile = 0;
  int Ring(int p, int i) const { return 1 + (p - 1) * segments + ((i % segments) + segments) % segments; }
};

Revolution BuildRevolution(const std::vector<ProfilePoint>& profile, int segments,
                           const std::function<bool(int, int)>& skip, Builder& b) {
  const int n = static_cast<int>(profile.size());
  Revolution rev{segments, n};
  b.Vertex({0.0, 0.0, profile.front().z});
  for (int p = 1; p + 1 < n; ++p) {
    for (int i = 0; i < segments; ++i) {
      const Eigen::Vector2d c = Column(i, segments);
      b.Vertex({profile[p].radius * c.x(), profile[p].radius * c.y(), profile[p].z});
    }
  }
  const int top = b.Vertex({0.0, 0.0, profile.back().z});
  // d/du x d/ds points to the right of the profile direction: outward for a
  // counter-clockwise profile (bottom pole -> out -> up -> top pole).
  for (int i = 0; i < segments; ++i) b.Tri(0, rev.Ring(1, i + 1), rev.Ring(1, i));
  for (int p = 1; p + 2 < n; ++p) {
    for (int i = 0; i < segments; ++i) {
      if (skip && skip(p, i)) continue;
      b.Quad(rev.Ring(p, i), rev.Ring(p, i + 1), rev.Ring(p + 1, i + 1), rev.Ring(p + 1, i));
    }
  }
  for (int i = 0; i < segments; ++i) b.Tri(rev.Ring(n - 2, i), rev.Ring(n - 2, i + 1), top);
  return rev;
}

void CheckProfile(const std::vector<ProfilePoint>& profile) {
  const int n = static_cast<int>(profile.size());
  IMAP_CHECK_ARG(n >= 3, fmt::format("profile needs >= 3 points, got {}", n));
  IMAP_CHECK_ARG(profile.front().radius == 0.0 && profile.back().radius == 0.0,
                 fmt::format("profile must start and end on the axis (radius 0), got radii {} and {}",
                             profile.front().radius, profile.back().radius));
  double twice_area = 0.0;
  for (int p = 0; p < n; ++p) {
    const ProfilePoint& a = profile[p];
    const ProfilePoint& c = profile[(p + 1) % n];
    IMAP_CHECK_ARG(std::isfinite(a.radius) && std::isfinite(a.z),
                   fmt::format("profile[{}] is not finite", p));
    if (p > 0 && p + 1 < n) {
      IMAP_CHECK_ARG(a.radius > 0.0,
                     fmt::format("profile[{}].radius must be > 0, got {}", p, a.radius));
    }
    if (p + 1 < n) {
      IMAP_CHECK_ARG(a.radius != c.radius || a.z != c.z,
                     fmt::format("profile[{}] and profile[{}] coincide", p, p + 1));
    }
    twice_area += a.radius * c.z - c.radius * a.z;
  }
  IMAP_CHECK_ARG(twice_area > 0.0,
                 fmt::format("profile must run counter-clockwise in (radius, z) (bottom, outward, up), "
                             "signed area {}",
                             0.5 * twice_area));
}

// Quarter ellipse centred (rc, zc) with semi-axes (ar, az): radius rc + ar sin t,
// height zc - az cos t, t from t0 to t1 in `steps` steps (both ends included).
void AppendEllipse(std::vector<ProfilePoint>& out, double rc, double zc, double ar, double az,
                   double t0, double t1, int steps) {
  for (int k = 0; k <= steps; ++k) {
    const double t = t0 + (t1 - t0) * k / steps;
    out.push_back({rc + ar * std::sin(t), zc - az * std::cos(t)});
  }
}

}  // namespace

Mesh MakeBox(double sx, double sy, double sz) {
  CheckPositive(sx, "sx");
  CheckPositive(sy, "sy");
  CheckPositive(sz, "sz");
  Builder b;
  for (int k = 0; k < 8; ++k) {
    b.Vertex({(k & 1 ? 0.5 : -0.5) * sx, (k & 2 ? 0.5 : -0.5) * sy, (k & 4 ? 0.5 : -0.5) * sz});
  }
  // Corner k has bit 0 = +x, bit 1 = +y, bit 2 = +z; faces counter-clockwise from outside.
  b.Quad(0, 2, 3, 1);  // -z
  b.Quad(4, 5, 7, 6);  // +z
  b.Quad(0, 1, 5, 4);  // -y
  b.Quad(2, 6, 7, 3);  // +y
  b.Quad(0, 4, 6, 2);  // -x
  b.Quad(1, 3, 7, 5);  // +x
  return std::move(b.mesh);
}

Mesh MakeCube(double side) {
  CheckPositive(side, "side");
  return MakeBox(side, side, side);
}

Mesh MakeTetrahedron(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                     const Eigen::Vector3d& d) {
  const double det = (b - a).dot((c - a).cross(d - a));
  const double scale = std::max({(b - a).norm(), (c - a).norm(), (d - a).norm()});
  IMAP_CHECK_ARG(std::isfinite(det) && std::abs(det) > 1e-12 * scale * scale * scale,
                 fmt::format("tetrahedron corners are coplanar (6 * volume = {})", det));
  Builder m;
  m.Vertex(a);
  m.Vertex(b);
  m.Vertex(c);
  m.Vertex(d);
  // For det > 0, (b - a) x (c - a) points towards d, so face abc is reversed.
  if (det > 0.0) {
    m.Tri(0, 2, 1);
    m.Tri(0, 1, 3);
    m.Tri(1, 2, 3);
    m.Tri(0, 3, 2);
  } else {
    m.Tri(0, 1, 2);
    m.Tri(0, 3, 1);
    m.Tri(1, 3, 2);
    m.Tri(0, 2, 3);
  }
  return std::move(m.mesh);
}

Mesh MakeCylinder(double radius, double height, int segments) {
  CheckPositive(radius, "radius");
  CheckPositive(height, "height");
  CheckSegments(segments, 3, "segments");
  const double h = 0.5 * height;
  Builder b;
  b.mesh.vertices.reserve(2 * segments + 2);
  for (int i = 0; i < segments; ++i) {
    const Eigen::Vector2d c = radius * Column(i, segments);
    b.Vertex({c.x(), c.y(), -h});
    b.Vertex({c.x(), c.y(), h});
  }
  const int bottom = b.Vertex({0, 0, -h});
  const int top = b.Vertex({0, 0, h});
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    b.Quad(2 * i, 2 * j, 2 * j + 1, 2 * i + 1);
    b.Tri(bottom, 2 * j, 2 * i);
    b.Tri(top, 2 * i + 1, 2 * j + 1);
  }
  return std::move(b.mesh);
}

Mesh MakeIcosphere(double radius, int subdivisions) {
  CheckPositive(radius, "radius");
  IMAP_CHECK_ARG(subdivisions >= 0 && subdivisions <= 9,
                 fmt::format("subdivisions must be in [0, 9], got {}", subdivisions));
  const double t = 0.5 * (1.0 + std::sqrt(5.0));
  Builder b;
  const double corners[12][3] = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                 {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                 {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (const auto& c : corners) b.Vertex(Eigen::Vector3d(c[0], c[1], c[2]).normalized());
  const int faces[20][3] = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                            {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                            {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                            {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (const auto& f : faces) b.Tri(f[0], f[1], f[2]);
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int i, int j) {
      const std::pair<int, int> key = std::minmax(i, j);
      const auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      const int v = b.Vertex((b.mesh.vertices[i] + b.mesh.vertices[j]).normalized());
      midpoint.emplace(key, v);
      return v;
    };
    std::vector<Mesh::Triangle> next;
    next.reserve(4 * b.mesh.triangles.size());
    for (const Mesh::Triangle& f : b.mesh.triangles) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      next.emplace_back(f[0], ab, ca);
      next.emplace_back(f[1], bc, ab);
      next.emplace_back(f[2], ca, bc);
      next.emplace_back(ab, bc, ca);
    }
    b.mesh.triangles = std::move(next);
  }
  b.mesh.Scale(radius);
  return std::move(b.mesh);
}

Mesh MakeTorus(double major_radius, double minor_radius, int major_segments, int minor_segments) {
  CheckPositive(major_radius, "major_radius");
  CheckPositive(minor_radius, "minor_radius");
  IMAP_CHECK_ARG(minor_radius < major_radius,
                 fmt::format("minor_radius {} must be < major_radius {}", minor_radius, major_radius));
  CheckSegments(major_segments, 3, "major_segments");
  CheckSegments(minor_segments, 3, "minor_segments");
  Builder b;
  b.mesh.vertices.reserve(major_segments * minor_segments);
  for (int i = 0; i < major_segments; ++i) {
    const Eigen::Vector2d u = Column(i, major_segments);
    for (int j = 0; j < minor_segments; ++j) {
      const Eigen::Vector2d v = Column(j, minor_segments);
      const double rho = major_radius + minor_radius * v.x();
      b.Vertex({rho * u.x(), rho * u.y(), minor_radius * v.y()});
    }
  }
  auto id = [&](int i, int j) { return (i % major_segments) * minor_segments + (j % minor_segments); };
  // d/du x d/dv is the outward normal for this parametrisation.
  for (int i = 0; i < major_segments; ++i) {
    for (int j = 0; j < minor_segments; ++j) b.Quad(id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
  }
  return std::move(b.mesh);
}

Mesh MakeRevolution(const std::vector<ProfilePoint>& profile, int segments) {
  CheckSegments(segments, 3, "segments");
  CheckProfile(profile);
  Builder b;
  BuildRevolution(profile, segments, nullptr, b);
  return std::move(b.mesh);
}

Mesh MakeBottle(double body_radius, double height, int segments) {
  CheckPositive(body_radius, "body_radius");
  CheckPositive(height, "height");
  CheckSegments(segments, 3, "segments");
  const double R = body_radius, h = height, neck = 0.35 * R;
  std::vector<ProfilePoint> p = {{0, 0}, {0.9 * R, 0}, {R, 0.02 * h}, {R, 0.6 * h}};
  // Shoulder: cosine blend from the body to the neck between 0.6 h and 0.8 h.
  constexpr int kShoulder = 6;
  for (int k = 1; k <= kShoulder; ++k) {
    const double s = static_cast<double>(k) / kShoulder;
    p.push_back({neck + (R - neck) * 0.5 * (1.0 + std::cos(kPi * s)), (0.6 + 0.2 * s) * h});
  }
  p.push_back({neck, 0.96 * h});
  p.push_back({1.15 * neck, 0.97 * h});  // lip
  p.push_back({1.15 * neck, h});
  p.push_back({0, h});
  return MakeRevolution(p, segments);
}

Mesh MakeDrinkingGlass(double radius, double height, int segments) {
  CheckPositive(radius, "radius");
  CheckPositive(height, "height");
  CheckSegments(segments, 3, "segments");
  const double R = radius, h = height, stem = 0.06 * R, wall = 0.05 * R;
  const double zb = 0.45 * h;  // the bowl's outer ellipse reaches the axis here
  const double H = h - zb;     // vertical semi-axis of the outer bowl
  std::vector<ProfilePoint> p = {{0, 0}, {0.8 * R, 0}, {0.8 * R, 0.015 * h}, {0.12 * R, 0.05 * h},
                                 {stem, 0.08 * h}};
  // Outer bowl: quarter ellipse centred (0, h) with semi-axes (R, H), starting at the stem radius.
  const double t0 = std::asin(stem / R);
  AppendEllipse(p, 0.0, h, R, H, t0, 0.5 * kPi, 12);
  // Inner bowl: concentric ellipse with semi-axes (R - wall, H - wall), so nested inside.
  std::vector<ProfilePoint> inner;
  AppendEllipse(inner, 0.0, h, R - wall, H - wall, 0.1, 0.5 * kPi, 12);
  p.insert(p.end(), inner.rbegin(), inner.rend());
  p.push_back({0, h - (H - wall)});
  return MakeRevolution(p, segments);
}

Mesh MakeBowl(double radius, double height, double wall, int segments) {
  CheckPositive(radius, "radius");
  CheckPositive(height, "height");
  CheckPositive(wall, "wall");
  CheckSegments(segments, 3, "segments");
  const double R = radius, H = height, foot = 0.45 * R;
  IMAP_CHECK_ARG(wall < 0.5 * H && wall < 0.5 * (R - foot),
                 fmt::format("wall {} must be < height / 2 = {} and < 0.275 radius = {}", wall, 0.5 * H,
                             0.5 * (R - foot)));
  // Flat bottom out to `foot`, then concentric quarter ellipses centred (foot, H):
  // outer semi-axes (R - foot, H), inner (R - foot - wall, H - wall); nested.
  std::vector<ProfilePoint> p = {{0, 0}};
  AppendEllipse(p, foot, H, R - foot, H, 0.0, 0.5 * kPi, 12);
  std::vector<ProfilePoint> inner;
  AppendEllipse(inner, foot, H, R - foot - wall, H - wall, 0.0, 0.5 * kPi, 12);
  p.insert(p.end(), inner.rbegin(), inner.rend());
  p.push_back({0, wall});
  return MakeRevolution(p, segments);
}

Mesh MakeMug(double radius, double height, double wall, int segments) {
  CheckPositive(radius, "radius");
  CheckPositive(height, "height");
  CheckPositive(wall, "wall");
  CheckSegments(segments, 8, "segments");
  IMAP_CHECK_ARG(wall < 0.5 * radius && wall < 0.25 * height,
                 fmt::format("wall {} must be < radius / 2 = {} and < height / 4 = {}", wall,
                             0.5 * radius, 0.25 * height));
  const double R = radius, h = height;
  // The handle: a tube of radius b along a half circle of radius a in the XZ plane,
  // centred on the wall at z = h/2, leaving the wall horizontally at z = h/2 +- a.
  // Each end is stitched into a window of 2cw x 2cw quads cut from the outer-wall
  // grid, so the tube radius is b = cw columns of arc length.
  const double column = 2.0 * kPi * R / segments;
  const int cw = std::max(1, static_cast<int>(std::lround(kMugTubeFraction * h / column)));
  const double b = cw * column, a = 0.25 * h, zm = 0.5 * h;
  IMAP_CHECK_ARG(b <= 0.15 * h && cw * 2.0 * kPi / segments <= 0.25 * kPi,
                 fmt::format("segments = {} too few for the handle of a mug of radius {} and height {} "
                             "(tube radius {} > 0.15 height)",
                             segments, R, h, b));
  const double z_window[2] = {zm - a, zm + a};  // bottom, top attachment heights

  // Outer-wall levels, roughly one column apart, with 2cw rows inside each window.
  std::vector<double> levels = {0.0};
  auto fill_to = [&](double z1) {
    const double z0 = levels.back();
    const int n = std::max(1, static_cast<int>(std::lround((z1 - z0) / column)));
    for (int k = 1; k <= n; ++k) levels.push_back(k == n ? z1 : z0 + (z1 - z0) * k / n);
  };
  int window_level0[2];  // index of each window's lowest level
  for (int w = 0; w < 2; ++w) {
    fill_to(z_window[w] - b);
    window_level0[w] = static_cast<int>(levels.size()) - 1;
    for (int k = 1; k <= 2 * cw; ++k) levels.push_back(z_window[w] - b + b * k / cw);
  }
  fill_to(h);

  // Cup profile: bottom, outer wall (profile index 1 + level), rim, inner wall, inner bottom.
  std::vector<ProfilePoint> profile = {{0, 0}};
  for (const double z : levels) profile.push_back({R, z});
  profile.push_back({R - wall, h});
  profile.push_back({R - wall, wall});
  profile.push_back({0, wall});
  auto in_window = [&](int p, int i) {
    const int c = i < segments / 2 ? i : i - segments;  // signed column, 0 on +X
    if (c < -cw || c >= cw) return false;
    for (const int l0 : window_level0) {
      if (p >= 1 + l0 && p < 1 + l0 + 2 * cw) return true;
    }
    return false;
  };
  Builder m;
  const Revolution body = BuildRevolution(profile, segments, in_window, m);

  // Window boundary loops, walked so that the tube's cross-section angle alpha
  // (from N towards +Y, N = +Z at the top end and -Z at the bottom end) increases:
  // start at the middle of the near edge, go towards +Y, around, and back.
  auto window_loop = [&](int near, int far) {
    std::vector<int> loop;
    const int step = far > near ? 1 : -1;
    for (int c = 0; c < cw; ++c) loop.push_back(body.Ring(near, c));
    for (int p = near; p != far; p += step) loop.push_back(body.Ring(p, cw));
    for (int c = cw; c > -cw; --c) loop.push_back(body.Ring(far, c));
    for (int p = far; p != near; p -= step) loop.push_back(body.Ring(p, -cw));
    for (int c = -cw; c < 0; ++c) loop.push_back(body.Ring(near, c));
    return loop;
  };
  const int bottom_low = 1 + window_level0[0], top_low = 1 + window_level0[1];
  const std::vector<int> top_loop = window_loop(top_low + 2 * cw, top_low);
  const std::vector<int> bottom_loop = window_loop(bottom_low, bottom_low + 2 * cw);
  const int L = static_cast<int>(top_loop.size());
  std::vector<double> alpha(L);
  for (int k = 0; k < L; ++k) {
    const Eigen::Vector3d& v = m.mesh.vertices[top_loop[k]];
    const double t = std::atan2(v.y(), v.z() - z_window[1]);
    alpha[k] = t < 0.0 ? t + 2.0 * kPi : t;
  }

  // Circular rings along the arc, phi from phi_s (top) to pi - phi_s (bottom);
  // an odd count puts one ring at phi = pi/2, the handle's outermost point.
  const double phi_s = std::asin(std::min(0.5, 0.5 * b / a));
  const int num_circles = std::max(9, (segments / 2) | 1);
  std::vector<std::vector<int>> tube_rings = {top_loop};
  for (int j = 0; j < num_circles; ++j) {
    const double phi = phi_s + (kPi - 2.0 * phi_s) * j / (num_circles - 1);
    const Eigen::Vector3d C(R + a * std::sin(phi), 0.0, zm + a * std::cos(phi));
    const Eigen::Vector3d N(std::sin(phi), 0.0, std::cos(phi));
    std::vector<int> ring(L);
    for (int k = 0; k < L; ++k) {
      ring[k] = m.Vertex(C + b * (std::cos(alpha[k]) * N + std::sin(alpha[k]) * Eigen::Vector3d::UnitY()));
    }
    tube_rings.push_back(std::move(ring));
  }
  tube_rings.push_back(bottom_loop);
  // d/dphi x d/dalpha is outward; the loop edges then run opposite to the body's.
  for (size_t r = 0; r + 1 < tube_rings.size(); ++r) {
    const std::vector<int>& p = tube_rings[r];
    const std::vector<int>& q = tube_rings[r + 1];
    for (int k = 0; k < L; ++k) m.Quad(p[k], q[k], q[(k + 1) % L], p[(k + 1) % L]);
  }
  // Drop the wall-grid vertices that were strictly inside the windows.
  std::vector<int> new_index(m.mesh.num_vertices(), -1);
  for (const Mesh::Triangle& t : m.mesh.triangles) {
    for (int k = 0; k < 3; ++k) new_index[t[k]] = 0;
  }
  Mesh out;
  for (int v = 0; v < m.mesh.num_vertices(); ++v) {
    if (new_index[v] == 0) {
      new_index[v] = out.num_vertices();
      out.vertices.push_back(m.mesh.vertices[v]);
    }
  }
  out.triangles.reserve(m.mesh.triangles.size());
  for (const Mesh::Triangle& t : m.mesh.triangles) out.triangles.emplace_back(new_index[t[0]], new_index[t[1]], new_index[t[2]]);
  return out;
}

Mesh MakeBanana(double length, double radius, int segments, int rings) {
  CheckPositive(length, "length");
  CheckPositive(radius, "radius");
  IMAP_CHECK_ARG(radius < 0.25 * length,
                 fmt::format("radius {} must be < length / 4 = {}", radius, 0.25 * length));
  CheckSegments(segments, 3, "segments");
  CheckSegments(rings, 2, "rings");
  // Spine: arc of radius Rc = length spanning 60 degrees (chord = length), bulging
  // towards +Y, shifted so that the spine's bounding box is centred at the origin.
  const double Rc = length, span = kPi / 3.0;
  const double y_shift = -0.5 * (Rc * std::cos(0.5 * span) + Rc);
  auto spine = [&](double t) {
    const double psi = 0.5 * kPi + 0.5 * span - span * t;  // t = 0 at -X end, 1 at +X end
    return Eigen::Vector3d(Rc * std::cos(psi), Rc * std::sin(psi) + y_shift, 0.0);
  };
  // Tube radius: flat in the middle, rounded (r ~ sqrt(distance)) at the ends.
  auto tube = [&](double t) { return radius * std::sqrt(1.0 - std::pow(std::abs(2.0 * t - 1.0), 4)); };
  Builder b;
  b.Vertex(spine(0.0));
  for (int k = 1; k < rings; ++k) {
    const double t = static_cast<double>(k) / rings;
    const Eigen::Vector3d c = spine(t);
    const Eigen::Vector3d n_out = (c - Eigen::Vector3d(0, y_shift, 0)).normalized();
    for (int i = 0; i < segments; ++i) {
      const Eigen::Vector2d a = Column(i, segments);
      b.Vertex(c + tube(t) * (a.x() * n_out + a.y() * Eigen::Vector3d::UnitZ()));
    }
  }
  const int last = b.Vertex(spine(1.0));
  auto id = [&](int k, int i) { return 1 + (k - 1) * segments + (i % segments); };
  // Spine tangent T runs towards +X and (n_out, z, T) is right-handed, so
  // d/dtheta x d/dt is outward; the caps face -T at t = 0 and +T at t = 1.
  for (int i = 0; i < segments; ++i) b.Tri(0, id(1, i + 1), id(1, i));
  for (int k = 1; k + 1 < rings; ++k) {
    for (int i = 0; i < segments; ++i) b.Quad(id(k, i), id(k, i + 1), id(k + 1, i + 1), id(k + 1, i));
  }
  for (int i = 0; i < segments; ++i) b.Tri(last, id(rings - 1, i), id(rings - 1, i + 1));
  return std::move(b.mesh);
}

Mesh MakeLShape(double a, double b, double t, double h) {
  CheckPositive(a, "a");
  CheckPositive(b, "b");
  CheckPositive(t, "t");
  CheckPositive(h, "h");
  IMAP_CHECK_ARG(t < a && t < b, fmt::format("thickness t = {} must be < a = {} and < b = {}", t, a, b));
  // Counter-clockwise L outline, outer corner first; centred bounding box.
  const double outline[6][2] = {{0, 0}, {a, 0}, {a, t}, {t, t}, {t, b}, {0, b}};
  Builder m;
  for (int top = 0; top < 2; ++top) {
    for (const auto& q : outline) m.Vertex({q[0] - 0.5 * a, q[1] - 0.5 * b, (top ? 0.5 : -0.5) * h});
  }
  // The outline is star-shaped from its outer corner 0: fan caps.
  for (int k = 1; k + 1 < 6; ++k) {
    m.Tri(0, k + 1, k);          // bottom, facing -z
    m.Tri(6, 6 + k, 6 + k + 1);  // top, facing +z
  }
  for (int k = 0; k < 6; ++k) {
    const int j = (k + 1) % 6;
    m.Quad(k, j, 6 + j, 6 + k);
  }
  return std::move(m.mesh);
}

}  // namespace imap::geometry
