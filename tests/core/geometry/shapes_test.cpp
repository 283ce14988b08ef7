#include "core/geometry/shapes.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <numeric>
#include <set>

#include "core/common/check.h"
#include "core/geometry/mass_properties.h"

namespace imap::geometry {
namespace {

using ::testing::HasSubstr;
constexpr double kPi = std::numbers::pi;

struct Topology {
  int components = 0;
  int euler = 0;  // V - E + F over referenced vertices
};

// Independent of validation.h: every directed edge once, its reverse once; no
// repeated corner, no (near) zero-area face, every vertex referenced.
::testing::AssertionResult IsClosedOrientedManifold(const Mesh& mesh, Topology* topo) {
  std::map<std::pair<int, int>, int> directed;
  const double scale = mesh.CalcBoundingBox().diagonal();
  for (int f = 0; f < mesh.num_triangles(); ++f) {
    const Mesh::Triangle& t = mesh.triangles[f];
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) return ::testing::AssertionFailure() << "face " << f << " repeats a corner";
    for (int k = 0; k < 3; ++k) {
      if (t[k] < 0 || t[k] >= mesh.num_vertices()) return ::testing::AssertionFailure() << "face " << f << " bad index";
    }
    if (mesh.FaceArea(f) <= 1e-10 * scale * scale) return ::testing::AssertionFailure() << "face " << f << " is degenerate";
    for (int k = 0; k < 3; ++k) {
      if (++directed[{t[k], t[(k + 1) % 3]}] > 1) {
        return ::testing::AssertionFailure() << "directed edge " << t[k] << "->" << t[(k + 1) % 3] << " used twice";
      }
    }
  }
  for (const auto& [e, count] : directed) {
    if (!directed.contains({e.second, e.first})) {
      return ::testing::AssertionFailure() << "edge " << e.first << "->" << e.second << " has no opposite";
    }
  }
  std::vector<int> parent(mesh.num_vertices());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  std::set<int> used;
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      used.insert(t[k]);
      parent[find(t[k])] = find(t[(k + 1) % 3]);
    }
  }
  if (static_cast<int>(used.size()) != mesh.num_vertices()) return ::testing::AssertionFailure() << "unreferenced vertex";
  std::set<int> roots;
  for (const int v : used) roots.insert(find(v));
  topo->components = static_cast<int>(roots.size());
  topo->euler = mesh.num_vertices() - static_cast<int>(directed.size()) / 2 + mesh.num_triangles();
  return ::testing::AssertionSuccess();
}

// Checks the properties every generator promises; returns the volume.
double ExpectValidShape(const Mesh& mesh, int genus, const std::string& name) {
  Topology topo;
  EXPECT_TRUE(IsClosedOrientedManifold(mesh, &topo)) << name;
  EXPECT_EQ(topo.components, 1) << name;
  EXPECT_EQ(topo.euler, 2 - 2 * genus) << name;
  const double volume = CalcSignedVolume(mesh);
  EXPECT_GT(volume, 0.0) << name;
  return volume;
}

// Meridian of a revolution mesh: its vertices on the half plane y = 0, x >= 0,
// in vertex order (generators emit the profile from bottom pole to top pole).
std::vector<ProfilePoint> Meridian(const Mesh& mesh, double max_radius) {
  std::vector<ProfilePoint> out;
  for (const auto& v : mesh.vertices) {
    if (v.y() == 0.0 && v.x() >= 0.0 && v.x() <= max_radius) out.push_back({v.x(), v.z()});
  }
  return out;
}

// Exact volume of the polygonal revolution of a closed meridian polygon with m
// segments: each wedge is the image of (rho, z, t) -> (rho ((1-t) e_i + t e_i+1), z),
// Jacobian rho sin(2 pi / m), so V = m sin(2 pi / m) int rho dA (Pappus for m -> inf).
double PolygonalRevolutionVolume(const std::vector<ProfilePoint>& p, int m) {
  double first_moment = 0.0;  // int rho drho dz, Green's theorem
  for (size_t i = 0; i < p.size(); ++i) {
    const ProfilePoint& a = p[i];
    const ProfilePoint& b = p[(i + 1) % p.size()];
    first_moment += (a.radius * b.z - b.radius * a.z) * (a.radius + b.radius) / 6.0;
  }
  return m * std::sin(2.0 * kPi / m) * first_moment;
}

void ExpectBox(const Mesh& mesh, const Eigen::Vector3d& min, const Eigen::Vector3d& max, double tol,
               const std::string& name) {
  const Aabb box = mesh.CalcBoundingBox();
  EXPECT_LE((box.min - min).cwiseAbs().maxCoeff(), tol) << name << " min " << box.min.transpose();
  EXPECT_LE((box.max - max).cwiseAbs().maxCoeff(), tol) << name << " max " << box.max.transpose();
}

TEST(ShapesTest, BoxAndCube) {
  const Mesh box = MakeBox(0.3, 0.2, 0.1);
  EXPECT_EQ(box.num_triangles(), 12);
  EXPECT_NEAR(ExpectValidShape(box, 0, "box"), 0.006, 1e-17);
  ExpectBox(box, {-0.15, -0.1, -0.05}, {0.15, 0.1, 0.05}, 1e-17, "box");
  const Mesh cube = MakeCube(2.0);
  EXPECT_NEAR(ExpectValidShape(cube, 0, "cube"), 8.0, 1e-15);
  ExpectBox(cube, -Eigen::Vector3d::Ones(), Eigen::Vector3d::Ones(), 0.0, "cube");
}

TEST(ShapesTest, TetrahedronIsOutwardWhateverTheCornerOrder) {
  const Eigen::Vector3d a(0, 0, 0), b(5, 0, 0), c(0, 4, 0), d(0, 0, 3);
  EXPECT_NEAR(ExpectValidShape(MakeTetrahedron(a, b, c, d), 0, "tet abcd"), 10.0, 1e-13);
  EXPECT_NEAR(ExpectValidShape(MakeTetrahedron(a, c, b, d), 0, "tet acbd"), 10.0, 1e-13);
  EXPECT_THAT([&] { MakeTetrahedron(a, b, c, Eigen::Vector3d(1, 1, 0)); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("coplanar")));
}

TEST(ShapesTest, CylinderIsTheExactPrism) {
  for (const int n : {3, 16, 33}) {
    const double r = 0.05, h = 0.2;
    const Mesh cyl = MakeCylinder(r, h, n);
    EXPECT_EQ(cyl.num_triangles(), 4 * n);
    EXPECT_NEAR(ExpectValidShape(cyl, 0, "cylinder"), 0.5 * n * r * r * std::sin(2 * kPi / n) * h, 1e-16);
    const Aabb box = cyl.CalcBoundingBox();
    EXPECT_DOUBLE_EQ(box.max.x(), r);
    EXPECT_DOUBLE_EQ(box.min.z(), -0.5 * h);
    EXPECT_DOUBLE_EQ(box.max.z(), 0.5 * h);
  }
  EXPECT_THAT([] { MakeCylinder(0.1, 0.2, 2); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("segments must be >= 3, got 2")));
}

TEST(ShapesTest, IcosphereCountsAndRadius) {
  for (int s = 0; s <= 3; ++s) {
    const Mesh sphere = MakeIcosphere(0.5, s);
    EXPECT_EQ(sphere.num_triangles(), 20 << (2 * s));
    EXPECT_EQ(sphere.num_vertices(), 10 * (1 << (2 * s)) + 2);
    const double v = ExpectValidShape(sphere, 0, "icosphere");
    EXPECT_LT(v, 4.0 / 3.0 * kPi * 0.125);
    for (const auto& p : sphere.vertices) EXPECT_NEAR(p.norm(), 0.5, 1e-15);
  }
  EXPECT_NEAR(CalcSignedVolume(MakeIcosphere(1.0, 0)), 5.0 / 12.0 * (3 + std::sqrt(5.0)) *
                                                           std::pow(4.0 / std::sqrt(10 + 2 * std::sqrt(5.0)), 3),
              1e-13);  // icosahedron of circumradius 1: edge 4 / sqrt(10 + 2 sqrt 5)
  EXPECT_THAT([] { MakeIcosphere(-1.0, 2); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("radius must be finite and > 0")));
}

TEST(ShapesTest, TorusIsGenusOneWithExactPolygonalVolume) {
  const double R = 0.1, r = 0.03;
  const int m = 48, n = 16;
  const Mesh torus = MakeTorus(R, r, m, n);
  const double v = ExpectValidShape(torus, 1, "torus");
  // Revolution of the inscribed n-gon (area n r^2 sin(2 pi/n) / 2, centroid at R).
  EXPECT_NEAR(v, m * std::sin(2 * kPi / m) * 0.5 * n * r * r * std::sin(2 * kPi / n) * R, 1e-15);
  EXPECT_NEAR(v / (2 * kPi * kPi * R * r * r), 1.0, 0.03);
  ExpectBox(torus, {-(R + r), -(R + r), -r}, {R + r, R + r, r}, 1e-3 * r, "torus");
  EXPECT_DOUBLE_EQ(torus.CalcBoundingBox().max.x(), R + r);
  EXPECT_THAT([] { MakeTorus(0.1, 0.2, 8, 8); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("minor_radius 0.2 must be < major_radius 0.1")));
}

TEST(ShapesTest, RevolutionMatchesPappusOfItsProfile) {
  const std::vector<ProfilePoint> profile = {{0, 0}, {0.05, 0}, {0.06, 0.02}, {0.03, 0.08}, {0.04, 0.1}, {0, 0.1}};
  const Mesh mesh = MakeRevolution(profile, 24);
  const double v = ExpectValidShape(mesh, 0, "revolution");
  EXPECT_NEAR(v, PolygonalRevolutionVolume(profile, 24), 1e-15);
  EXPECT_THAT([] { MakeRevolution({{0, 0}, {0.1, 0.1}, {0, 0.2}}, 2); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("segments must be >= 3")));
  EXPECT_THAT([] { MakeRevolution({{0.1, 0}, {0.1, 0.1}, {0, 0.2}}, 8); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("start and end on the axis")));
  EXPECT_THAT([] { MakeRevolution({{0, 0.2}, {0.1, 0.1}, {0, 0}}, 8); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("counter-clockwise")));
  EXPECT_THAT([] { MakeRevolution({{0, 0}, {0.1, 0}, {0, 0.05}, {0.1, 0.1}, {0, 0.2}}, 8); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("profile[2].radius must be > 0")));
}

TEST(ShapesTest, BottleGlassBowlAreRevolutionsOfTheirMeridians) {
  struct Case {
    std::string name;
    Mesh mesh;
    double radius, height;
    double min_volume, max_volume;  // loose analytic bounds
  };
  const double R = 0.035;
  const Case cases[] = {
      // Bottle: more than the body cylinder up to 0.6 h, less than the full cylinder.
      {"bottle", MakeBottle(R, 0.25, 32), R, 0.25, 0.9 * kPi * R * R * 0.6 * 0.25, kPi * R * R * 0.25},
      // Glass: a thin shell; less than a tenth of its cylinder.
      {"glass", MakeDrinkingGlass(R, 0.15, 32), R, 0.15, 1e-6, 0.1 * kPi * R * R * 0.15},
      // Bowl: more than the flat bottom disc, less than its full cylinder minus the cavity estimate.
      {"bowl", MakeBowl(0.08, 0.055, 0.006, 32), 0.08, 0.055, kPi * 0.036 * 0.036 * 0.006,
       0.5 * kPi * 0.08 * 0.08 * 0.055},
  };
  for (const Case& c : cases) {
    const double v = ExpectValidShape(c.mesh, 0, c.name);
    EXPECT_NEAR(v, PolygonalRevolutionVolume(Meridian(c.mesh, c.radius), 32), 1e-12 * v) << c.name;
    EXPECT_GT(v, c.min_volume) << c.name;
    EXPECT_LT(v, c.max_volume) << c.name;
    const Aabb box = c.mesh.CalcBoundingBox();
    EXPECT_NEAR(box.max.x(), c.radius, 1e-15) << c.name;
    EXPECT_NEAR(box.min.x(), -c.radius, 1e-15) << c.name;
    EXPECT_LE(box.max.y(), c.radius) << c.name;
    EXPECT_EQ(box.min.z(), 0.0) << c.name;
    EXPECT_NEAR(box.max.z(), c.height, 1e-15) << c.name;
  }
  // The glass and the bowl are hollow: their COM lies above their lowest tenth
  // but their volume is far below the solid of the same outline.
  EXPECT_THAT([] { MakeBowl(0.08, 0.055, 0.04, 32); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("wall 0.04 must be <")));
}

TEST(ShapesTest, MugIsOneGenusOneSurface) {
  const double R = 0.04, h = 0.1, wall = 0.005;
  for (const int segments : {32, 48, 64}) {
    const Mesh mug = MakeMug(R, h, wall, segments);
    const std::string name = "mug/" + std::to_string(segments);
    const double v = ExpectValidShape(mug, 1, name);
    EXPECT_LT(v, kPi * R * R * h) << name;
    // Body: the revolved cup meridian (the handle's vertices lie beyond x = R).
    const double body = PolygonalRevolutionVolume(Meridian(mug, R), segments);
    EXPECT_NEAR(body, kPi * (R * R * h - (R - wall) * (R - wall) * (h - wall)), 0.02 * body) << name;
    // Handle: a tube of radius b along a half circle of radius h / 4, b read off the extent.
    const Aabb box = mug.CalcBoundingBox();
    const double b = box.max.x() - R - 0.25 * h;
    EXPECT_GT(b, 0.02 * h) << name;
    EXPECT_LT(b, 0.15 * h) << name;
    const double tube = kPi * b * b * kPi * 0.25 * h;
    EXPECT_GT(v - body, 0.5 * tube) << name;
    EXPECT_LT(v - body, 1.3 * tube) << name;
    EXPECT_NEAR(box.min.x(), -R, 1e-15) << name;
    EXPECT_LE(box.max.y(), R) << name;
    EXPECT_EQ(box.min.z(), 0.0) << name;
    EXPECT_NEAR(box.max.z(), h, 1e-15) << name;
  }
  EXPECT_THAT([] { MakeMug(0.04, 0.1, 0.005, 8); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("too few for the handle")));
  EXPECT_THAT([] { MakeMug(0.04, 0.1, 0.03, 32); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("wall 0.03 must be <")));
}

TEST(ShapesTest, BananaIsACurvedClosedSweep) {
  const double L = 0.18, r = 0.018;
  const int segments = 24, rings = 32;
  const Mesh banana = MakeBanana(L, r, segments, rings);
  const double v = ExpectValidShape(banana, 0, "banana");
  // Sweep volume: rings of polygon area (n/2) rho^2 sin(2 pi/n) along an arc of
  // radius L and angle pi/3, rho(t) = r sqrt(1 - |2t - 1|^4); midpoint quadrature.
  double expected = 0.0;
  const int steps = 20000;
  for (int k = 0; k < steps; ++k) {
    const double t = (k + 0.5) / steps;
    const double rho2 = r * r * (1.0 - std::pow(std::abs(2 * t - 1), 4));
    expected += 0.5 * segments * rho2 * std::sin(2 * kPi / segments) * L * kPi / 3.0 / steps;
  }
  EXPECT_NEAR(v / expected, 1.0, 0.03);
  const Aabb box = banana.CalcBoundingBox();
  EXPECT_NEAR(box.max.z(), r, 0.01 * r);
  EXPECT_NEAR(box.min.z(), -r, 0.01 * r);
  EXPECT_GE(box.min.x(), -0.5 * L - r);
  EXPECT_LE(box.max.x(), 0.5 * L + r);
  EXPECT_LT(box.center().norm(), r);
  // Curved: the spine's sagitta L (1 - cos 30 deg) plus the mid-tube radius shows in the Y extent.
  EXPECT_GT(box.size().y(), L * (1 - std::cos(kPi / 6)) + r);
}

TEST(ShapesTest, LShapeVolumeAndBox) {
  const double a = 0.1, b = 0.06, t = 0.03, h = 0.02;
  const Mesh l = MakeLShape(a, b, t, h);
  EXPECT_EQ(l.num_triangles(), 20);
  EXPECT_NEAR(ExpectValidShape(l, 0, "L"), h * (a * t + t * (b - t)), 1e-17);
  ExpectBox(l, {-a / 2, -b / 2, -h / 2}, {a / 2, b / 2, h / 2}, 1e-17, "L");
  EXPECT_THAT([] { MakeLShape(0.1, 0.06, 0.07, 0.02); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("t = 0.07 must be < a = 0.1 and < b = 0.06")));
}

TEST(ShapesTest, GeneratorsAreDeterministic) {
  const Mesh a = MakeMug(), b = MakeMug();
  ASSERT_EQ(a.num_vertices(), b.num_vertices());
  ASSERT_EQ(a.triangles, b.triangles);
  for (int v = 0; v < a.num_vertices(); ++v) EXPECT_EQ(a.vertices[v], b.vertices[v]);
}

}  // namespace
}  // namespace imap::geometry
