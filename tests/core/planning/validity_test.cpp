#include "core/planning/validity.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <ompl/base/ScopedState.h>

#include "core/common/check.h"
#include "core/common/rng.h"
#include "core/planning/roadmap.h"
#include "core/robot/kinematics.h"
#include "planning_test_util.h"

namespace imap::planning {
namespace {

using ::testing::HasSubstr;
using testing::DefaultScene;
using testing::SceneFromText;

/// Points on every link's collision shapes in the link frame (box corners, cylinder rims).
std::vector<std::pair<int, Eigen::Vector3d>> SurfacePoints(const robot::RobotModel& m) {
  std::vector<std::pair<int, Eigen::Vector3d>> pts;
  for (int l = 0; l < m.num_links(); ++l) {
    for (const robot::CollisionShape& s : m.links()[static_cast<std::size_t>(l)].collisions) {
      if (s.type == robot::ShapeType::kBox) {
        for (int c = 0; c < 8; ++c) {
          const Eigen::Vector3d p(c & 1 ? 0.5 : -0.5, c & 2 ? 0.5 : -0.5, c & 4 ? 0.5 : -0.5);
          pts.emplace_back(l, s.X_LG * p.cwiseProduct(s.size));
        }
      } else if (s.type == robot::ShapeType::kCylinder) {
        for (int c = 0; c < 16; ++c) {
          const double a = c * M_PI / 4;
          pts.emplace_back(l, s.X_LG * Eigen::Vector3d(s.size[0] * std::cos(a), s.size[0] * std::sin(a),
                                                      (c < 8 ? 0.5 : -0.5) * s.size[1]));
        }
      }
    }
  }
  return pts;
}

/// Largest ratio (measured arc length of a robot surface point) / CalcDisplacementBound over
/// 50 random motions of `space` (each of at most 0.5 per coordinate; with `turns_only`, turns of
/// the base by 0.5 rad in place); fails the test when a point moves further than the bound.
double TightestDisplacementRatio(const RobotSpace& space, const RobotValidity& v, const Eigen::Isometry3d& X_WM,
                                 bool turns_only = false) {
  const robot::RobotModel& m = space.robot();
  const auto pts = SurfacePoints(m);
  EXPECT_GT(pts.size(), 20u);
  SeededStateSampler sampler(space, 3);
  ompl::base::ScopedState<> a(space.space()), b(space.space()), c(space.space());
  robot::RobotData d0(m), d1(m);
  Eigen::VectorXd q0 = space.q_template(), q1 = q0;
  double tightest = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    sampler.sampleUniform(a.get());
    sampler.sampleUniformNear(b.get(), a.get(), 0.5);
    if (turns_only) {
      std::vector<double> reals(static_cast<std::size_t>(space.dimension()));
      space.ToReals(a.get(), reals.data());
      reals[2] = std::remainder(reals[2] + 0.5, 2.0 * M_PI);
      space.FromReals(reals.data(), b.get());
    }
    const double bound = v.CalcDisplacementBound(a.get(), b.get());
    // Arc length of every point along the interpolated motion, sampled finely (a lower bound
    // on the true arc length, which the bound must exceed).
    double worst = 0.0;
    std::vector<double> arc(pts.size(), 0.0);
    space.FromState(a.get(), q0);
    robot::CalcForwardKinematics(m, q0, d0, X_WM);
    for (int k = 1; k <= 200; ++k) {
      space.space()->interpolate(a.get(), b.get(), k / 200.0, c.get());
      space.FromState(c.get(), q1);
      robot::CalcForwardKinematics(m, q1, d1, X_WM);
      for (std::size_t p = 0; p < pts.size(); ++p) {
        const auto& [l, p_L] = pts[p];
        arc[p] += (d1.X_WL[static_cast<std::size_t>(l)] * p_L - d0.X_WL[static_cast<std::size_t>(l)] * p_L).norm();
      }
      std::swap(d0, d1);
    }
    for (double x : arc) worst = std::max(worst, x);
    EXPECT_LE(worst, bound * (1 + 1e-9)) << "trial " << trial;
    tightest = std::max(tightest, worst / bound);
  }
  return tightest;
}

TEST(ValidityTest, DisplacementBoundHoldsForMeasuredPointMotion) {
  const auto scene = DefaultScene();
  const auto& ri = scene->robots()[0];
  RobotSpace space(ri.collision->robot, ri.q_start);
  RobotValidity v(scene, scene::SceneState(*scene), 0, space, StaticFilter(), 0.02);
  EXPECT_GT(TightestDisplacementRatio(space, v, ri.X_WM), 0.2);  // conservative but not absurdly so
}

// With only the base planned the arm is rigid at its travel pose: a turn is bounded by the
// extent at that pose, not over all arm configurations (the bound stays sound and gets tight).
TEST(ValidityTest, BaseOnlyDisplacementBoundUsesTheFixedArmExtent) {
  const auto scene = DefaultScene();
  const auto& ri = scene->robots()[0];
  SpaceOptions base_only;
  base_only.plan_arm = false;
  RobotSpace space(ri.collision->robot, ri.q_start, base_only);
  RobotValidity v(scene, scene::SceneState(*scene), 0, space, StaticFilter(), 0.02);
  EXPECT_GT(TightestDisplacementRatio(space, v, ri.X_WM), 0.2);
  EXPECT_GT(TightestDisplacementRatio(space, v, ri.X_WM, /*turns_only=*/true), 0.8);
}

TEST(ValidityTest, MotionThroughThinWallIsRejected) {
  // A 1 cm wall between two free base poses: a check at the endpoints only would pass.
  const auto scene = SceneFromText(R"({
    "name": "thin",
    "environment": [{"name": "wall", "pose": {"xyz": [3.0, 2.0, 0.5]}, "box": [0.01, 4.0, 1.0]}],
    "robots": [{"name": "jido", "model": "robots/jido.json", "base": [2.0, 2.0, 0.0],
      "configuration": {"arm_joint2": -0.3, "arm_joint3": 2.2, "arm_joint5": 1.2}}]})");
  const auto& ri = scene->robots()[0];
  SpaceOptions o;
  o.plan_arm = false;
  RobotSpace space(ri.collision->robot, ri.q_start, o);
  RobotValidity v(scene, scene::SceneState(*scene), 0, space, scene::CollisionFilter{}, 0.02);
  ompl::base::ScopedState<> a(space.space()), b(space.space());
  Eigen::VectorXd q = ri.q_start;
  space.ToState(q, a.get());
  q[0] = 4.2;
  space.ToState(q, b.get());
  EXPECT_TRUE(v.IsValid(a.get()));
  EXPECT_TRUE(v.IsValid(b.get()));
  EXPECT_FALSE(v.CheckMotion(a.get(), b.get()));
  EXPECT_FALSE(v.CheckMotion(b.get(), a.get()));
  double t = -1;
  EXPECT_FALSE(v.CheckMotionFrom(a.get(), b.get(), &t));
  EXPECT_GT(t, 0.0);
  EXPECT_LT(t, 1.0);
  EXPECT_EQ(v.CalcSteps(a.get(), b.get(), 0.02), static_cast<int>(std::ceil(2.2 / 0.02 - 1e-9)));
  // Static filter ignores nothing here (the wall is environment); a filter without the
  // environment lets the motion through.
  EXPECT_TRUE(v.CheckMotionWith(a.get(), b.get(), DynamicFilter()));
}

TEST(ValidityTest, RobotExtentBoundsEveryShapePointAndIsTighterThanOverAllConfigurations) {
  const auto scene = DefaultScene();
  Rng rng(11);
  for (const scene::RobotInstance& ri : scene->robots()) {
    const robot::RobotModel& m = ri.model();
    const std::vector<double> shape_radii = CalcShapeRadii(m);
    robot::RobotData data(m);
    const auto pts = SurfacePoints(m);
    ASSERT_FALSE(pts.empty()) << ri.name;
    for (int trial = 0; trial < 20; ++trial) {
      Eigen::VectorXd q = ri.q_start;
      if (trial > 0) {
        for (int i = 0; i < m.num_q(); ++i)
          if (std::isfinite(m.q_lower()[i]) && std::isfinite(m.q_upper()[i])) q[i] = rng.Uniform(m.q_lower()[i], m.q_upper()[i]);
      }
      const RobotExtent e = CalcRobotExtent(m, shape_radii, q, ri.X_WM, data);
      EXPECT_LE(e.horizontal_radius, e.radius + 1e-12);
      EXPECT_LE(e.radius, CalcRobotRadius(m) + 1e-9) << ri.name;
      const Eigen::Vector3d p_WR = data.X_WL[0].translation();
      for (const auto& [l, p_L] : pts) {
        const Eigen::Vector3d p_RP_W = data.X_WL[static_cast<std::size_t>(l)] * p_L - p_WR;
        EXPECT_LE(p_RP_W.norm(), e.radius + 1e-9) << ri.name << " link " << l;
        EXPECT_LE(p_RP_W.head<2>().norm(), e.horizontal_radius + 1e-9) << ri.name << " link " << l;
      }
    }
    // At the travel pose the robot is far smaller than over all its configurations.
    EXPECT_LT(CalcRobotExtent(m, shape_radii, ri.q_start, ri.X_WM, data).horizontal_radius, CalcRobotRadius(m)) << ri.name;
  }
}

/// Options of jido's space over the flat (the model's base allows +-20 m): base + arm, or base
/// only with the arm at its start pose.
SpaceOptions FlatOptions(const scene::SceneModel& scene, bool arm) {
  SpaceOptions o;
  o.plan_arm = arm;
  o.base_region = CalcEnvironmentRegion(scene);
  return o;
}

/// Valid states of `space` in `v`'s world and random motions from them of every length (up
/// to `reach` per coordinate), deterministic for the seed.
std::vector<std::pair<std::vector<double>, std::vector<double>>> RandomMotions(const RobotSpace& space,
                                                                              const RobotValidity& v, int count,
                                                                              std::uint64_t seed, double reach) {
  SeededStateSampler sampler(space, seed);
  Rng rng(seed);
  ompl::base::ScopedState<> a(space.space()), b(space.space());
  std::vector<std::pair<std::vector<double>, std::vector<double>>> out;
  std::vector<double> ra(static_cast<std::size_t>(space.dimension())), rb(ra.size());
  while (static_cast<int>(out.size()) < count) {
    sampler.sampleUniform(a.get());
    if (!v.IsValid(a.get())) continue;
    sampler.sampleUniformNear(b.get(), a.get(), rng.Uniform(0.05, reach));
    space.ToReals(a.get(), ra.data());
    space.ToReals(b.get(), rb.data());
    out.emplace_back(ra, rb);
  }
  return out;
}

// Clearance certificates only skip states they prove free: the certified check's verdict is
// CheckMotion's on every motion (full and dynamic filters, base + arm and base only, in the
// default scene with its objects and other robots), with fewer collision queries.
TEST(ValidityTest, CertifiedMotionCheckGivesCheckMotionsVerdictWithFewerQueries) {
  const auto scene = DefaultScene();
  const auto& ri = scene->robots()[0];
  for (const bool arm : {true, false}) {
    RobotSpace space(ri.collision->robot, ri.q_start, FlatOptions(*scene, arm));
    RobotValidity v(scene, scene::SceneState(*scene), 0, space, scene::CollisionFilter{}, 0.02);
    ompl::base::ScopedState<> a(space.space()), b(space.space());
    int valid = 0, invalid = 0;
    long plain_checks = 0, certified_checks = 0;
    const auto motions = RandomMotions(space, v, 300, arm ? 5 : 6, arm ? 1.5 : 3.0);
    for (std::size_t i = 0; i < motions.size(); ++i) {
      space.FromReals(motions[i].first.data(), a.get());
      space.FromReals(motions[i].second.data(), b.get());
      long c0 = v.num_checks();
      const bool plain = v.CheckMotion(a.get(), b.get());
      long c1 = v.num_checks();
      const bool certified = v.CheckMotionCertified(a.get(), b.get());
      const long c2 = v.num_checks();
      ASSERT_EQ(certified, plain) << (arm ? "base+arm" : "base only") << " motion " << i;
      if (v.IsValid(b.get())) {
        EXPECT_EQ(v.CheckMotionCertified(a.get(), b.get(), /*s2_valid=*/true), plain) << i;
      }
      EXPECT_EQ(v.CheckMotionCertifiedWith(a.get(), b.get(), DynamicFilter()),
                v.CheckMotionWith(a.get(), b.get(), DynamicFilter())) << i;
      valid += plain ? 1 : 0;
      invalid += plain ? 0 : 1;
      if (plain) {
        plain_checks += c1 - c0;
        certified_checks += c2 - c1;
      }
    }
    EXPECT_GT(valid, 30) << arm;
    EXPECT_GT(invalid, 30) << arm;
    // Base only: a tenth of the queries (measured 516 vs 5009); with the arm moving 1.5 rad per
    // joint, self pairs and link clearances certify less (11216 vs 13346).
    EXPECT_LT(certified_checks * (arm ? 1 : 3), plain_checks) << arm;
    EXPECT_GT(v.num_certificates(), 0);
  }
}

// A path checked against the movable objects and other robots alone between two states free
// of them (a roadmap edge re-validated in a world) starts from its ends' certificates: the
// verdict is still CheckMotionWith's, paths they cover whole cost no collision query, and each
// of those is free of them at a tenth of the resolution too.
TEST(ValidityTest, DynamicCheckBetweenFreeEndsCertifiesFromTheEndsFirst) {
  const auto scene = DefaultScene();
  const auto& ri = scene->robots()[0];
  const scene::CollisionFilter dyn = DynamicFilter();
  for (const bool arm : {true, false}) {
    RobotSpace space(ri.collision->robot, ri.q_start, FlatOptions(*scene, arm));
    RobotValidity v(scene, scene::SceneState(*scene), 0, space, scene::CollisionFilter{}, 0.02);
    RobotValidity fine(scene, scene::SceneState(*scene), 0, space, scene::CollisionFilter{}, 0.002);
    ompl::base::ScopedState<> a(space.space()), b(space.space());
    int blocked = 0, without_query = 0;
    const auto motions = RandomMotions(space, v, 300, arm ? 11 : 12, arm ? 1.5 : 3.0);
    for (std::size_t i = 0; i < motions.size(); ++i) {
      space.FromReals(motions[i].first.data(), a.get());
      space.FromReals(motions[i].second.data(), b.get());
      if (!v.IsValidWith(b.get(), dyn)) continue;  // a is valid (RandomMotions)
      const bool plain = v.CheckMotionWith(a.get(), b.get(), dyn);
      const long c0 = v.num_checks();
      ASSERT_EQ(v.CheckMotionCertifiedWith(a.get(), b.get(), dyn, /*s2_valid=*/true), plain)
          << (arm ? "base+arm" : "base only") << " motion " << i;
      blocked += plain ? 0 : 1;
      if (plain && v.num_checks() == c0) {
        ++without_query;
        EXPECT_TRUE(fine.CheckMotionWith(a.get(), b.get(), dyn)) << (arm ? "base+arm" : "base only") << " motion " << i;
      }
    }
    // Measured 32 and 66 paths without a query, 12 and 25 blocked (base+arm, base only).
    EXPECT_GT(without_query, arm ? 20 : 40) << arm;
    EXPECT_GT(blocked, 5) << arm;
  }
}

// Every state a certificate covers is free, checked at a tenth of the resolution, about both
// ends of random motions in the default scene (walls, furniture, objects, other robots, self
// pairs while the arm moves); and certificates are not vacuous.
TEST(ValidityTest, CertifiedSpansAreFreeAtTenTimesTheResolution) {
  const auto scene = DefaultScene();
  const auto& ri = scene->robots()[0];
  for (const bool arm : {true, false}) {
    RobotSpace space(ri.collision->robot, ri.q_start, FlatOptions(*scene, arm));
    RobotValidity v(scene, scene::SceneState(*scene), 0, space, scene::CollisionFilter{}, 0.02);
    ompl::base::ScopedState<> a(space.space()), b(space.space()), c(space.space());
    int useful = 0;
    const auto motions = RandomMotions(space, v, 150, arm ? 7 : 8, arm ? 1.5 : 3.0);
    for (std::size_t i = 0; i < motions.size(); ++i) {
      space.FromReals(motions[i].first.data(), a.get());
      space.FromReals(motions[i].second.data(), b.get());
      const int n = v.CalcSteps(a.get(), b.get(), 0.002);  // ten times finer
      for (const double t_s : {0.0, 1.0}) {
        if (t_s == 1.0 && !v.IsValid(b.get())) continue;
        const double tau = v.CalcFreeSpan(a.get(), b.get(), t_s, scene::CollisionFilter{});
        ASSERT_GE(tau, 0.0);
        ASSERT_LE(tau, 1.0);
        if (tau * n >= 20) ++useful;
        for (int k = 0; k <= n; ++k) {
          const double t = static_cast<double>(k) / n;
          if (std::abs(t - t_s) >= tau) continue;
          space.space()->interpolate(a.get(), b.get(), t, c.get());
          ASSERT_TRUE(v.IsValid(c.get())) << (arm ? "base+arm" : "base only") << " motion " << i << " t_s " << t_s
                                          << " tau " << tau << " t " << t;
        }
      }
    }
    EXPECT_GT(useful, arm ? 15 : 100) << arm;  // measured 26 and 180 (of 300 certificates)
  }
}

// The per-link and per-self-pair bounds the certificates use hold for measured point motion
// (random motions of the whole arm by up to 3 rad per joint, the base moving and turning): no
// surface point of link l travels further than link_d[l], and the distance between a point of
// one link of a self pair and a point of the other changes by at most pair_d * |t - t'|. They
// are tighter than the whole-robot bound D where it matters: the proximal links, and the pairs
// whose links share most of the chain.
TEST(ValidityTest, PerLinkAndSelfPairDisplacementBoundsHoldAndAreTighterThanTheWholeRobotBound) {
  const auto scene = DefaultScene();
  const auto& ri = scene->robots()[0];
  const robot::RobotModel& m = ri.model();
  RobotSpace space(ri.collision->robot, ri.q_start);
  RobotValidity v(scene, scene::SceneState(*scene), 0, space, StaticFilter(), 0.02);
  const auto pts = SurfacePoints(m);
  const auto& pairs = ri.collision->self_pairs;
  ASSERT_GT(pairs.size(), 5u);
  SeededStateSampler sampler(space, 11);
  ompl::base::ScopedState<> a(space.space()), b(space.space()), c(space.space());
  robot::RobotData d0(m), d1(m), dc(m);
  Eigen::VectorXd q = space.q_template();
  std::vector<double> link_d, pair_d;
  std::vector<double> link_ratio(static_cast<std::size_t>(m.num_links()), 0.0), pair_ratio(pairs.size(), 0.0);
  double proximal_share = 0.0;  // mean of link_d / D over the arm's first link
  const std::optional<int> arm1_link = m.FindLink("arm_link1");
  ASSERT_TRUE(arm1_link.has_value());
  const int arm1 = *arm1_link;
  constexpr int kTrials = 40, kSteps = 100;
  for (int trial = 0; trial < kTrials; ++trial) {
    sampler.sampleUniform(a.get());
    sampler.sampleUniformNear(b.get(), a.get(), 3.0);
    if (trial % 2 == 1) {
      // The arm alone (the base's motion would dominate the arm links' bounds).
      std::vector<double> ra(static_cast<std::size_t>(space.dimension())), rb(ra.size());
      space.ToReals(a.get(), ra.data());
      space.ToReals(b.get(), rb.data());
      std::copy(ra.begin(), ra.begin() + 3, rb.begin());
      space.FromReals(rb.data(), b.get());
    }
    const double D = v.CalcDisplacementBound(a.get(), b.get());
    v.CalcLinkDisplacementBounds(a.get(), b.get(), link_d, pair_d);
    ASSERT_EQ(link_d.size(), static_cast<std::size_t>(m.num_links()));
    ASSERT_EQ(pair_d.size(), pairs.size());
    for (double x : link_d) EXPECT_LE(x, D * (1 + 1e-12));
    proximal_share += link_d[static_cast<std::size_t>(arm1)] / D / kTrials;
    // Arc length per surface point (sampled: a lower bound on the true one).
    std::vector<double> arc(pts.size(), 0.0);
    space.FromState(a.get(), q);
    robot::CalcForwardKinematics(m, q, d0, ri.X_WM);
    const robot::RobotData start = d0;
    for (int k = 1; k <= kSteps; ++k) {
      space.space()->interpolate(a.get(), b.get(), static_cast<double>(k) / kSteps, c.get());
      space.FromState(c.get(), q);
      robot::CalcForwardKinematics(m, q, d1, ri.X_WM);
      for (std::size_t p = 0; p < pts.size(); ++p) {
        const auto& [l, p_L] = pts[p];
        arc[p] += (d1.X_WL[static_cast<std::size_t>(l)] * p_L - d0.X_WL[static_cast<std::size_t>(l)] * p_L).norm();
      }
      // Self pairs: every point pair's distance change since the start, against pair_d * t.
      const double t = static_cast<double>(k) / kSteps;
      for (std::size_t pr = 0; pr < pairs.size(); ++pr) {
        const auto [la, lb] = pairs[pr];
        double worst = 0.0;
        for (const auto& [l1, p1] : pts) {
          if (l1 != la) continue;
          for (const auto& [l2, p2] : pts) {
            if (l2 != lb) continue;
            const double before = (start.X_WL[static_cast<std::size_t>(la)] * p1 - start.X_WL[static_cast<std::size_t>(lb)] * p2).norm();
            const double now = (d1.X_WL[static_cast<std::size_t>(la)] * p1 - d1.X_WL[static_cast<std::size_t>(lb)] * p2).norm();
            worst = std::max(worst, std::abs(now - before));
          }
        }
        EXPECT_LE(worst, pair_d[pr] * t * (1 + 1e-9) + 1e-12) << "trial " << trial << " pair " << m.links()[static_cast<std::size_t>(la)].name
                                                             << " - " << m.links()[static_cast<std::size_t>(lb)].name;
        if (pair_d[pr] > 0.0) pair_ratio[pr] = std::max(pair_ratio[pr], worst / (pair_d[pr] * t));
      }
      std::swap(d0, d1);
    }
    for (std::size_t p = 0; p < pts.size(); ++p) {
      const std::size_t l = static_cast<std::size_t>(pts[p].first);
      EXPECT_LE(arc[p], link_d[l] * (1 + 1e-9)) << "trial " << trial << " link " << m.links()[l].name;
      if (link_d[l] > 0.0 && trial % 2 == 1) link_ratio[l] = std::max(link_ratio[l], arc[p] / link_d[l]);
    }
  }
  // Not vacuous: the bounds come within a factor of the measured motion (measured worst ratios
  // over the arm-only motions 0.45-0.80 for the arm links, 0.23 for arm_link1, whose shape
  // sits on joint 1's axis; 0.33-0.80 for 16 of the 18 pairs), and the first arm link is
  // bounded by well under the whole robot's D (measured 0.25 of it on average).
  for (std::size_t l = 0; l < link_ratio.size(); ++l) {
    if (link_ratio[l] > 0.0) {
      EXPECT_GT(link_ratio[l], 0.2) << m.links()[l].name;
    }
  }
  int tight_pairs = 0;
  for (double r : pair_ratio) tight_pairs += r > 0.25 ? 1 : 0;
  EXPECT_GE(tight_pairs, static_cast<int>(pairs.size()) * 3 / 4);
  EXPECT_LT(proximal_share, 0.6);
}

// Certificates of self pairs alone (filter: self only, so nothing else constrains them) are
// sound: every state a certificate covers is free of self collision at a tenth of the
// resolution, about both ends and the middle of random arm motions of up to 3 rad per joint;
// and they are not vacuous.
TEST(ValidityTest, SelfPairCertificatesAreFreeAtTenTimesTheResolution) {
  const auto scene = DefaultScene();
  const auto& ri = scene->robots()[0];
  RobotSpace space(ri.collision->robot, ri.q_start, FlatOptions(*scene, true));
  scene::CollisionFilter self_only;
  self_only.environment = self_only.objects = self_only.other_robots = self_only.attached = false;
  RobotValidity v(scene, scene::SceneState(*scene), 0, space, self_only, 0.02);
  ompl::base::ScopedState<> a(space.space()), b(space.space()), c(space.space());
  int useful = 0, certificates = 0;
  const auto motions = RandomMotions(space, v, 150, 13, 3.0);
  for (std::size_t i = 0; i < motions.size(); ++i) {
    space.FromReals(motions[i].first.data(), a.get());
    space.FromReals(motions[i].second.data(), b.get());
    const int n = v.CalcSteps(a.get(), b.get(), 0.002);  // ten times finer
    for (const double t_s : {0.0, 0.5, 1.0}) {
      space.space()->interpolate(a.get(), b.get(), t_s, c.get());
      if (t_s > 0.0 && !v.IsValid(c.get())) continue;
      const double tau = v.CalcFreeSpan(a.get(), b.get(), t_s, self_only);
      ++certificates;
      if (tau * v.CalcSteps(a.get(), b.get(), 0.02) >= 10) ++useful;
      for (int k = 0; k <= n; ++k) {
        const double t = static_cast<double>(k) / n;
        if (std::abs(t - t_s) >= tau) continue;
        space.space()->interpolate(a.get(), b.get(), t, c.get());
        ASSERT_TRUE(v.IsValid(c.get())) << "motion " << i << " t_s " << t_s << " tau " << tau << " t " << t;
      }
    }
  }
  EXPECT_GT(useful, certificates / 2) << certificates;  // measured 320 of 369
}

// ProvesBlocked never contradicts CheckMotion (a proven-blocked motion is rejected by the plain
// check at the resolution, and its middle state is in collision), and it proves a fair share
// of the blocked random motions of the base across the flat (walls, tables, shelf, counter)
// without a collision query; with the environment filtered out it proves nothing.
TEST(ValidityTest, ProvesBlockedOnlyMotionsCheckMotionRejects) {
  const auto scene = DefaultScene();
  const auto& ri = scene->robots()[0];
  for (const bool arm : {true, false}) {
    RobotSpace space(ri.collision->robot, ri.q_start, FlatOptions(*scene, arm));
    RobotValidity v(scene, scene::SceneState(*scene), 0, space, scene::CollisionFilter{}, 0.02);
    RobotValidity static_only(scene, scene::SceneState(*scene), 0, space, StaticFilter(), 0.02);
    scene::CollisionFilter no_env;
    no_env.environment = false;
    RobotValidity without_env(scene, scene::SceneState(*scene), 0, space, no_env, 0.02);
    ompl::base::ScopedState<> a(space.space()), b(space.space()), mid(space.space());
    int blocked = 0, proven = 0;
    const auto motions = RandomMotions(space, v, 400, arm ? 17 : 19, 4.0);
    for (std::size_t i = 0; i < motions.size(); ++i) {
      space.FromReals(motions[i].first.data(), a.get());
      space.FromReals(motions[i].second.data(), b.get());
      const long checks = v.num_checks();
      const bool proves = v.ProvesBlocked(a.get(), b.get());
      EXPECT_EQ(v.num_checks(), checks);  // no collision query
      EXPECT_EQ(static_only.ProvesBlocked(a.get(), b.get()), proves) << i;  // the environment alone
      EXPECT_FALSE(without_env.ProvesBlocked(a.get(), b.get())) << i;
      const bool plain = v.CheckMotion(a.get(), b.get());
      blocked += plain ? 0 : 1;
      if (!proves) continue;
      ++proven;
      ASSERT_FALSE(plain) << (arm ? "base+arm" : "base only") << " motion " << i;
      // ... at one of the states CheckMotion checks (not only at the end).
      const int n = v.CalcSteps(a.get(), b.get(), 0.02);
      bool state_blocked = false;
      for (int k = 1; k < n && !state_blocked; ++k) {
        space.space()->interpolate(a.get(), b.get(), static_cast<double>(k) / n, mid.get());
        state_blocked = !v.IsValid(mid.get());
      }
      EXPECT_TRUE(state_blocked) << i;
    }
    EXPECT_GT(blocked, 100) << arm;
    // Measured 265 of 343 and 245 of 294 (the middle state alone: 169 and 140).
    EXPECT_GT(3 * proven, 2 * blocked) << arm << " " << proven << " of " << blocked;
  }
}

// Straight at a wall (the robot's front face square to it): the certificate stops short of
// the first contact (found by sampling at 0.1 mm), and not by much: a certificate radius made
// 10% larger would reach into the wall.
TEST(ValidityTest, CertificateStopsShortOfTheFirstContactAndIsTight) {
  const auto scene = SceneFromText(R"({
    "name": "thin",
    "environment": [{"name": "wall", "pose": {"xyz": [3.0, 2.0, 0.5]}, "box": [0.01, 4.0, 1.0]}],
    "robots": [{"name": "jido", "model": "robots/jido.json", "base": [2.0, 2.0, 0.0],
      "configuration": {"arm_joint2": -0.3, "arm_joint3": 2.2, "arm_joint5": 1.2}}]})");
  const auto& ri = scene->robots()[0];
  SpaceOptions o;
  o.plan_arm = false;
  RobotSpace space(ri.collision->robot, ri.q_start, o);
  RobotValidity v(scene, scene::SceneState(*scene), 0, space, scene::CollisionFilter{}, 0.02);
  ompl::base::ScopedState<> a(space.space()), b(space.space()), c(space.space());
  Eigen::VectorXd q = ri.q_start;
  space.ToState(q, a.get());
  q[0] = 4.2;
  space.ToState(q, b.get());
  ASSERT_TRUE(v.IsValid(a.get()));
  double t_contact = 1.0;
  for (int k = 0; k <= 22000; ++k) {
    space.space()->interpolate(a.get(), b.get(), k / 22000.0, c.get());
    if (!v.IsValid(c.get())) {
      t_contact = k / 22000.0;
      break;
    }
  }
  ASSERT_LT(t_contact, 1.0);
  const double tau = v.CalcFreeSpan(a.get(), b.get(), 0.0, scene::CollisionFilter{});
  EXPECT_LE(tau, t_contact);
  EXPECT_GT(tau * 1.1, t_contact);
  // Turned by 30 degrees the same motion still never certifies past the contact.
  q = ri.q_start;
  q[2] = M_PI / 6;
  space.ToState(q, a.get());
  q[0] = 4.2;
  space.ToState(q, b.get());
  t_contact = 1.0;
  for (int k = 0; k <= 22000; ++k) {
    space.space()->interpolate(a.get(), b.get(), k / 22000.0, c.get());
    if (!v.IsValid(c.get())) {
      t_contact = k / 22000.0;
      break;
    }
  }
  ASSERT_LT(t_contact, 1.0);
  const double tau_turned = v.CalcFreeSpan(a.get(), b.get(), 0.0, scene::CollisionFilter{});
  EXPECT_LE(tau_turned, t_contact);
  EXPECT_GT(tau_turned, 0.5 * t_contact);
  EXPECT_EQ(v.CheckMotionCertified(a.get(), b.get()), v.CheckMotion(a.get(), b.get()));
}

TEST(ValidityTest, RejectsBadArguments) {
  const auto scene = DefaultScene();
  const auto& ri = scene->robots()[0];
  RobotSpace space(ri.collision->robot, ri.q_start);
  EXPECT_THAT([&] { RobotValidity(scene, scene::SceneState(*scene), 7, space, {}, 0.02); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("robot index 7 out of range")));
  EXPECT_THAT([&] { RobotValidity(scene, scene::SceneState(*scene), 1, space, {}, 0.02); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("not for scene robot 'jido2'")));
  EXPECT_THAT([&] { RobotValidity(scene, scene::SceneState(*scene), 0, space, {}, 0.0); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("resolution must be > 0 m, got 0")));
  RobotValidity v(scene, scene::SceneState(*scene), 0, space, {}, 0.02);
  ompl::base::ScopedState<> a(space.space());
  space.ToState(ri.q_start, a.get());
  EXPECT_THAT([&] { v.CalcFreeSpan(a.get(), a.get(), 1.5, {}); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("t_s must be in [0, 1], got 1.5")));
}

// The planners' motion validator (MakeSpaceInformation) is the certified check: OMPL sees
// CheckMotion's verdicts, for fewer collision queries than the plain check.
TEST(ValidityTest, MotionValidatorGivesCheckMotionsVerdictWithFewerQueries) {
  const auto scene = DefaultScene();
  const auto& ri = scene->robots()[0];
  RobotSpace space(ri.collision->robot, ri.q_start, FlatOptions(*scene, false));
  RobotValidity v(scene, scene::SceneState(*scene), 0, space, scene::CollisionFilter{}, 0.02);
  RobotValidity plain(scene, scene::SceneState(*scene), 0, space, scene::CollisionFilter{}, 0.02);
  const auto si = MakeSpaceInformation(v);
  ompl::base::ScopedState<> a(space.space()), b(space.space());
  int valid = 0, invalid = 0;
  const auto motions = RandomMotions(space, v, 200, 7, 3.0);
  const long c0 = v.num_checks();
  for (std::size_t i = 0; i < motions.size(); ++i) {
    space.FromReals(motions[i].first.data(), a.get());
    space.FromReals(motions[i].second.data(), b.get());
    const bool expected = plain.CheckMotion(a.get(), b.get());
    ASSERT_EQ(si->checkMotion(a.get(), b.get()), expected) << i;
    valid += expected ? 1 : 0;
    invalid += expected ? 0 : 1;
  }
  EXPECT_GT(valid, 20);
  EXPECT_GT(invalid, 20);
  EXPECT_LT(v.num_checks() - c0, plain.num_checks());
  EXPECT_GT(v.num_certificates(), 0);
  EXPECT_EQ(plain.num_certificates(), 0);
}

}  // namespace
}  // namespace imap::planning
