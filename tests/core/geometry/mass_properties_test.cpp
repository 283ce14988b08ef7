#include "core/geometry/mass_properties.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "core/common/check.h"
#include "core/geometry/shapes.h"

namespace imap::geometry {
namespace {

using ::testing::HasSubstr;
constexpr double kPi = std::numbers::pi;

// Relative Frobenius distance.
double RelError(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) { return (a - b).norm() / b.norm(); }

Eigen::Matrix3d BoxInertia(double mass, double sx, double sy, double sz) {
  return Eigen::Vector3d(sy * sy + sz * sz, sx * sx + sz * sz, sx * sx + sy * sy).asDiagonal() * (mass / 12.0);
}

TEST(MassPropertiesTest, TetrahedronMatchesMirtichReference) {
  const Mesh tet = MakeTetrahedron({0, 0, 0}, {5, 0, 0}, {0, 4, 0}, {0, 0, 3});
  const MassProperties mp = CalcMassProperties(tet, /*density=*/1.0);
  EXPECT_NEAR(mp.volume, 10.0, 1e-12);
  EXPECT_NEAR(mp.mass, 10.0, 1e-12);
  EXPECT_TRUE(mp.center_of_mass.isApprox(Eigen::Vector3d(1.25, 1.0, 0.75), 1e-12));
  // Mirtich's volInt reference; off-diagonals are the negated products of inertia,
  // which are negative here (the solid lies in the positive octant), hence > 0.
  Eigen::Matrix3d expected;
  expected << 9.375, 2.5, 1.875,  //
      2.5, 12.75, 1.5,            //
      1.875, 1.5, 15.375;
  EXPECT_LT((mp.inertia - expected).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(MassPropertiesTest, MirtichCubeOfSide20) {
  const MassProperties mp = CalcMassProperties(MakeCube(20.0), 1.0);
  EXPECT_NEAR(mp.volume, 8000.0, 1e-9);
  EXPECT_LT(RelError(mp.inertia, Eigen::Matrix3d::Identity() * (8000.0 * 800.0 / 12.0)), 1e-12);
  EXPECT_NEAR(mp.max_radius, 10.0 * std::sqrt(3.0), 1e-12);
}

TEST(MassPropertiesTest, BoxMatchesAnalytic) {
  const double sx = 0.3, sy = 0.2, sz = 0.1, rho = 700.0;
  const MassProperties mp = CalcMassProperties(MakeBox(sx, sy, sz), rho);
  const double m = rho * sx * sy * sz;
  EXPECT_NEAR(mp.volume, sx * sy * sz, 1e-15);
  EXPECT_NEAR(mp.mass, m, 1e-12 * m);
  EXPECT_LT(mp.center_of_mass.norm(), 1e-15);
  EXPECT_LT(RelError(mp.inertia, BoxInertia(m, sx, sy, sz)), 1e-12);
  // Principal moments ascending: the axis along the longest side has the smallest moment.
  EXPECT_NEAR(mp.principal_moments[0], m / 12 * (sy * sy + sz * sz), 1e-12 * m);
  EXPECT_NEAR(mp.principal_moments[2], m / 12 * (sx * sx + sy * sy), 1e-12 * m);
  EXPECT_TRUE(mp.principal_axes.isApprox(Eigen::Matrix3d::Identity(), 1e-12));
  EXPECT_NEAR(mp.max_radius, 0.5 * std::sqrt(sx * sx + sy * sy + sz * sz), 1e-15);
}

TEST(MassPropertiesTest, FarTranslatedRotatedBoxKeepsPrecision) {
  const double sx = 0.3, sy = 0.2, sz = 0.1;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  X_WB.linear() = (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()) *
                   Eigen::AngleAxisd(-1.3, Eigen::Vector3d::UnitX()))
                      .toRotationMatrix();
  X_WB.translation() = Eigen::Vector3d(100, -50, 30);
  const MassProperties mp = CalcMassProperties(Transformed(MakeBox(sx, sy, sz), X_WB), 2.0);
  const double m = 2.0 * sx * sy * sz;
  const Eigen::Matrix3d R = X_WB.linear();
  EXPECT_NEAR(mp.volume, sx * sy * sz, 1e-9 * sx * sy * sz);
  EXPECT_LT((mp.center_of_mass - X_WB.translation()).norm(), 1e-9 * 0.3);
  EXPECT_LT(RelError(mp.inertia, R * BoxInertia(m, sx, sy, sz) * R.transpose()), 1e-9);
  // Principal axes recover the box axes up to sign.
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(std::abs(mp.principal_axes.col(k).dot(R.col(k))), 1.0, 1e-9);
}

TEST(MassPropertiesTest, RegularTetrahedronIsIsotropic) {
  // Regular tetrahedron of edge a: V = a^3 / (6 sqrt 2), I = m a^2 / 20 about any centroidal axis.
  const double s = 0.1;
  const Mesh tet = MakeTetrahedron({s, s, s}, {s, -s, -s}, {-s, s, -s}, {-s, -s, s});
  const double a = 2.0 * std::sqrt(2.0) * s;
  const MassProperties mp = CalcMassProperties(tet, 1000.0);
  const double V = a * a * a / (6.0 * std::sqrt(2.0));
  EXPECT_NEAR(mp.volume, V, 1e-14 * V);
  EXPECT_LT(mp.center_of_mass.norm(), 1e-16);
  EXPECT_LT(RelError(mp.inertia, Eigen::Matrix3d::Identity() * (1000.0 * V * a * a / 20.0)), 1e-12);
  EXPECT_NEAR(mp.max_radius, std::sqrt(3.0) * s, 1e-15);
}

TEST(MassPropertiesTest, PolygonalPrismIsExactAndApproachesCylinder) {
  // Regular n-gon prism of circumradius r: area A = n r^2 sin(b) / 2, polar moment
  // J = n r^4 sin(b) (2 + cos b) / 12 with b = 2 pi / n (fan of triangles (0, p, q),
  // int |x|^2 = A_t (p.p + q.q + p.q) / 6). Izz = h J, Ixx = Iyy = h J / 2 + A h^3 / 12.
  const double r = 0.05, h = 0.2;
  for (const int n : {3, 7, 64, 256}) {
    const double beta = 2.0 * kPi / n;
    const double A = 0.5 * n * r * r * std::sin(beta);
    const double J = n * std::pow(r, 4) * std::sin(beta) * (2.0 + std::cos(beta)) / 12.0;
    const MassProperties mp = CalcMassProperties(MakeCylinder(r, h, n), 1.0);
    EXPECT_NEAR(mp.volume, A * h, 1e-13 * A * h) << n;
    const Eigen::Matrix3d expected = Eigen::Vector3d(0.5 * h * J + A * h * h * h / 12.0,
                                                     0.5 * h * J + A * h * h * h / 12.0, h * J)
                                         .asDiagonal();
    EXPECT_LT(RelError(mp.inertia, expected), 1e-12) << n;
  }
  // Against the smooth cylinder: relative error of order (2 pi / n)^2 / 6.
  const int n = 256;
  const double V = kPi * r * r * h;
  const MassProperties mp = CalcMassProperties(MakeCylinder(r, h, n), 1.0);
  const double e = std::pow(2.0 * kPi / n, 2);
  EXPECT_NEAR(mp.volume / V, 1.0, e / 6.0 * 1.01);
  EXPECT_NEAR(mp.inertia(2, 2) / (0.5 * V * r * r), 1.0, e);
  EXPECT_NEAR(mp.inertia(0, 0) / (V * (3 * r * r + h * h) / 12.0), 1.0, e);
}

TEST(MassPropertiesTest, IcosphereBracketedByInscribedAndCircumscribedBalls) {
  const double R = 0.07;
  const Mesh sphere = MakeIcosphere(R, 5);
  // The polyhedron lies between the ball of radius r_in (nearest face plane) and
  // the ball of radius R; volume and every moment are monotone in the set.
  double r_in = R;
  for (int f = 0; f < sphere.num_triangles(); ++f) {
    r_in = std::min(r_in, std::abs(sphere.FaceNormal(f).dot(sphere.corner(f, 0))));
  }
  ASSERT_LT(r_in, R);
  ASSERT_GT(r_in, 0.999 * R);
  const MassProperties mp = CalcMassProperties(sphere, 1.0);
  auto ball_volume = [](double r) { return 4.0 / 3.0 * kPi * r * r * r; };
  auto ball_moment = [](double r) { return 8.0 * kPi / 15.0 * std::pow(r, 5); };
  EXPECT_GT(mp.volume, ball_volume(r_in));
  EXPECT_LT(mp.volume, ball_volume(R));
  EXPECT_LT(mp.center_of_mass.norm(), 1e-15);
  for (int k = 0; k < 3; ++k) {
    EXPECT_GT(mp.principal_moments[k], ball_moment(r_in));
    EXPECT_LT(mp.principal_moments[k], ball_moment(R));
  }
  EXPECT_NEAR(mp.max_radius, R, 1e-15);
  // Off-diagonals vanish by the icosahedral symmetry.
  EXPECT_LT(std::abs(mp.inertia(0, 1)) + std::abs(mp.inertia(1, 2)) + std::abs(mp.inertia(0, 2)),
            1e-12 * mp.inertia(0, 0));
}

TEST(MassPropertiesTest, ScalingLaws) {
  const Mesh torus = MakeTorus(0.1, 0.03, 24, 12);
  const MassProperties a = CalcMassProperties(torus, 1.0);
  for (const double s : {0.01, 3.0, 250.0}) {
    Mesh scaled = torus;
    scaled.Scale(s);
    const MassProperties b = CalcMassProperties(scaled, 1.0);
    EXPECT_NEAR(b.volume, a.volume * s * s * s, 1e-12 * b.volume) << s;
    EXPECT_LT(RelError(b.inertia, a.inertia * std::pow(s, 5)), 1e-12) << s;
    EXPECT_NEAR(b.max_radius, a.max_radius * s, 1e-12 * b.max_radius) << s;
  }
  // Density scales mass and inertia linearly, not the volume.
  const MassProperties c = CalcMassProperties(torus, 8.0);
  EXPECT_DOUBLE_EQ(c.volume, a.volume);
  EXPECT_LT(RelError(c.inertia, 8.0 * a.inertia), 1e-14);
}

TEST(MassPropertiesTest, PrincipalMomentsInvariantUnderRigidMotion) {
  const Mesh banana = MakeBanana();
  const MassProperties a = CalcMassProperties(banana, 950.0);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(2.1, Eigen::Vector3d(-0.3, 0.5, 0.8).normalized()).toRotationMatrix();
  X.translation() = Eigen::Vector3d(-3, 7, 1.5);
  const MassProperties b = CalcMassProperties(Transformed(banana, X), 950.0);
  EXPECT_LT((b.principal_moments - a.principal_moments).norm(), 1e-9 * a.principal_moments.norm());
  EXPECT_LT((b.center_of_mass - X * a.center_of_mass).norm(), 1e-12);
  EXPECT_LT(RelError(b.inertia, X.linear() * a.inertia * X.linear().transpose()), 1e-9);
  EXPECT_NEAR(b.max_radius, a.max_radius, 1e-12);
}

TEST(MassPropertiesTest, PrincipalAxesAreRightHandedAndDiagonalise) {
  const Mesh shapes[] = {MakeBanana(), MakeMug(), MakeLShape(), MakeTetrahedron({0, 0, 0}, {5, 0, 0}, {0, 4, 0}, {0, 0, 3})};
  for (const Mesh& mesh : shapes) {
    const MassProperties mp = CalcMassProperties(mesh, 1.0);
    const Eigen::Matrix3d& R = mp.principal_axes;
    EXPECT_NEAR(R.determinant(), 1.0, 1e-12);
    EXPECT_TRUE((R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-12));
    const Eigen::Matrix3d D = R.transpose() * mp.inertia * R;
    EXPECT_LT((D - Eigen::Matrix3d(mp.principal_moments.asDiagonal())).norm(), 1e-10 * mp.inertia.norm());
    EXPECT_LE(mp.principal_moments[0], mp.principal_moments[1]);
    EXPECT_LE(mp.principal_moments[1], mp.principal_moments[2]);
    // Deterministic sign: the largest component of the first two axes is positive.
    for (int k = 0; k < 2; ++k) {
      Eigen::Index i = 0;
      R.col(k).cwiseAbs().maxCoeff(&i);
      EXPECT_GT(R(i, k), 0.0);
    }
  }
}

TEST(MassPropertiesTest, InwardMeshDescribesTheSameSolid) {
  Mesh box = MakeBox(0.3, 0.2, 0.1);
  const MassProperties out = CalcMassProperties(box, 1.0);
  box.FlipOrientation();
  const MassProperties in = CalcMassProperties(box, 1.0);
  EXPECT_NEAR(in.volume, -out.volume, 1e-15);
  EXPECT_NEAR(in.mass, out.mass, 1e-15);
  EXPECT_LT(RelError(in.inertia, out.inertia), 1e-12);
  EXPECT_NEAR(CalcSignedVolume(box), -0.006, 1e-15);
}

TEST(MassPropertiesTest, SignedVolumeMatchesFullComputation) {
  Mesh mug = MakeMug();
  mug.Transform(Eigen::Isometry3d(Eigen::Translation3d(1e4, -2e4, 5e3)));
  EXPECT_NEAR(CalcSignedVolume(mug), CalcMassProperties(mug).volume, 1e-9 * CalcSignedVolume(mug));
  EXPECT_EQ(CalcSignedVolume(Mesh{}), 0.0);
}

TEST(MassPropertiesTest, RejectsBadInput) {
  const Mesh box = MakeBox(1, 1, 1);
  EXPECT_THAT([&] { CalcMassProperties(Mesh{}); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("no triangles")));
  EXPECT_THAT([&] { CalcMassProperties(box, 0.0); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("density must be finite and > 0")));
  EXPECT_THAT([&] { CalcMassProperties(box, -2.0); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("got -2")));
  EXPECT_THAT([&] { CalcMassProperties(box, std::nan("")); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("density")));
  // A closed but flat surface (two coincident triangles back to back).
  Mesh flat;
  flat.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  flat.triangles = {{0, 1, 2}, {0, 2, 1}};
  EXPECT_THAT([&] { CalcMassProperties(flat); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("zero volume")));
  Mesh bad = box;
  bad.triangles[3] = {0, 1, 8};
  EXPECT_THAT([&] { CalcMassProperties(bad); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("mesh.triangles[3] = (0, 1, 8)")));
  EXPECT_THAT([&] { CalcSignedVolume(bad); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("mesh.triangles[3]")));
  Mesh nan_box = box;
  nan_box.vertices[2].x() = std::nan("");
  EXPECT_THAT([&] { CalcMassProperties(nan_box); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("non-finite")));
}

}  // namespace
}  // namespace imap::geometry
