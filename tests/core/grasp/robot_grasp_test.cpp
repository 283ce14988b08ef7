#include "core/grasp/robot_grasp.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <optional>
#include <variant>

#include "core/grasp/quality.h"
#include "core/robot/kinematics.h"
#include "core/scene/scene_file.h"
#include "test_support.h"

namespace imap::grasp {
namespace {

using Eigen::Isometry3d;
using Eigen::Vector3d;

std::shared_ptr<const scene::SceneModel> DefaultScene() {
  static const auto scene = scene::LoadScene(testing::SourceDir() / "deploy/scenes/default.json",
                                             testing::SourceDir() / "deploy/models");
  return scene;
}

void ExpectValidRobotGrasp(const scene::SceneModel& scene, const scene::SceneState& state, int r, int o,
                           const RobotGrasp& g) {
  const robot::RobotModel& model = scene.robots()[r].model();
  robot::RobotData data(model);
  robot::CalcForwardKinematics(model, g.q, data, scene.robots()[r].X_WM);
  const Isometry3d X_WT = robot::CalcToolPose(model, data);
  EXPECT_LT((X_WT.translation() - g.X_WT.translation()).norm(), 1e-6);
  EXPECT_LT((X_WT.linear() - g.X_WT.linear()).norm(), 1e-6);
  // Whole robot free of collision, the grasped object included (fingers just touching).
  scene::CollisionData cd(scene);
  EXPECT_TRUE(scene::FindCollisions(scene, state, r, g.q, cd).empty());
  // Joint limits.
  EXPECT_TRUE((g.q.array() >= model.q_lower().array() - 1e-12).all());
  EXPECT_TRUE((g.q.array() <= model.q_upper().array() + 1e-12).all());
  // The reported fingertip gap, recomputed: every planned tip centre's distance to the nearest
  // sphere of the links the fingers move. The robot must realise the planned contacts.
  {
    const auto target = PrepareSceneGraspTarget(scene, state, o);
    double gap = 0.0;
    for (const Vector3d& t_O : g.grasp.fingertips) {
      const Vector3d t_W = target->X_WO * t_O;
      double best = std::numeric_limits<double>::infinity();
      for (int l = 0; l < model.num_links(); ++l) {
        const std::string& name = model.links()[static_cast<std::size_t>(l)].name;
        const bool hand_link = std::find(model.description().end_effector.links.begin(),
                                         model.description().end_effector.links.end(),
                                         name) != model.description().end_effector.links.end();
        if (!hand_link) continue;
        for (const robot::CollisionShape& c : model.links()[static_cast<std::size_t>(l)].collisions) {
          if (c.type != robot::ShapeType::kSphere) continue;
          best = std::min(best, ((data.X_WL[static_cast<std::size_t>(l)] * c.X_LG).translation() - t_W).norm());
        }
      }
      gap = std::max(gap, best);
    }
    EXPECT_NEAR(g.fingertip_gap, gap, 1e-9) << "candidate " << g.grasp.candidate;
    EXPECT_LE(g.fingertip_gap, 1e-4) << "candidate " << g.grasp.candidate;
  }
  // Contacts on the object's surface (in the object frame O), within 1e-6 of the object's size.
  const auto target = PrepareSceneGraspTarget(scene, state, o);
  const GraspObject& object = *target->grasp_object;
  for (const Contact& c : g.grasp.contacts) {
    const double d = (object.caster->ClosestPoint(c.point).point - c.point).norm();
    EXPECT_LT(d, 1e-6 * object.mass.max_radius) << "candidate " << g.grasp.candidate;
  }
  // Quality recomputed from the contacts (the planner fills it in after the robot stage).
  WrenchSpaceParams w;
  w.center_of_mass = object.mass.center_of_mass;
  w.torque_radius = object.mass.max_radius;
  QualityData qd;
  const HullMargin m = CalcEpsilonQuality(g.grasp.contacts, w, QualityMetric::kL1, qd);
  EXPECT_GT(g.grasp.quality.epsilon, 0.0);
  EXPECT_NEAR(g.grasp.quality.epsilon, m.epsilon, 1e-12) << "candidate " << g.grasp.candidate;
  EXPECT_DOUBLE_EQ(g.grasp.quality.total,
                   g.grasp.quality.epsilon * (1.0 - g.grasp.quality.stability_penalty) + g.grasp.quality.clearance_term);
}

TEST(RobotGraspTest, JidoGraspsTheBottleInTheDefaultScene) {
  const auto scene = DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido");
  const int o = scene->GetObject("bottle");
  GraspPlannerOptions opt;
  opt.max_grasps = 2;
  const RobotGraspResult res = PlanRobotGrasps(*scene, state, r, o, opt);
  ASSERT_EQ(res.status, GraspPlanStatus::kOk) << res.reason;
  for (const RobotGrasp& g : res.grasps) ExpectValidRobotGrasp(*scene, state, r, o, g);
}

// Thesis table 5.1 asks for up to 30 whole-robot grasps of an object. Most hand grasps of the
// bottle on the upper shelf board put jido's wrist sphere into the shelf: such a grasp is given
// up at its first colliding configuration (every arm solution puts the wrist there), and the 30
// grasps found are valid.
TEST(RobotGraspTest, JidoFindsThirtyBottleGraspsGivingUpThoseWhoseWristHitsTheShelf) {
  const auto scene = DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido");
  const int o = scene->GetObject("bottle");
  GraspPlannerOptions opt;
  opt.max_grasps = 30;
  const RobotGraspResult res = PlanRobotGrasps(*scene, state, r, o, opt);
  ASSERT_EQ(res.status, GraspPlanStatus::kOk) << res.reason;
  EXPECT_EQ(res.grasps.size(), 30u);
  EXPECT_GT(res.robot_stats.wrist_blocked, 10);
  EXPECT_LE(res.robot_stats.wrist_blocked, res.robot_stats.unreachable);
  for (const RobotGrasp& g : res.grasps) ExpectValidRobotGrasp(*scene, state, r, o, g);
  // The fingers end touching the bottle: 1e-5 m further closed, the robot collides.
  const robot::RobotModel& model = scene->robots()[r].model();
  const int finger = *model.FindQ("gripper_joint");
  scene::CollisionData cd(*scene);
  for (const RobotGrasp& g : res.grasps) {
    Eigen::VectorXd q = g.q;
    q[finger] -= 1e-5;
    EXPECT_TRUE(scene::IsInCollision(*scene, state, r, q, cd)) << "candidate " << g.grasp.candidate;
  }
  // Bit-identical with three evaluation threads.
  opt.threads = 3;
  const RobotGraspResult res3 = PlanRobotGrasps(*scene, state, r, o, opt);
  ASSERT_EQ(res3.grasps.size(), res.grasps.size());
  for (std::size_t i = 0; i < res.grasps.size(); ++i) {
    EXPECT_EQ(res3.grasps[i].grasp.candidate, res.grasps[i].grasp.candidate);
    EXPECT_EQ(res3.grasps[i].q, res.grasps[i].q);
  }
  EXPECT_EQ(res3.robot_stats.wrist_blocked, res.robot_stats.wrist_blocked);
}

// The multi-finger hand models are the robots' hands (FitMultiFingerHand): for any finger and
// spread value, the model's fingertip centre (CalcFingertip in the tool frame T = H) is the
// centre of the robot's tip sphere by forward kinematics of the URDF (jido2: the BH8's spread
// turning fingers 1 and 2 about their knuckles, the distal links mimicking the medial ones;
// human: three-link fingers, the middle joint mimicking the first, the distal two thirds of the
// middle), theta being the closing angle (+-q, growing from open to closed); and the hand body
// of a grasp holds every collision shape of the robot's hand where forward kinematics puts it.
TEST(RobotGraspTest, MultiFingerHandModelsAreTheRobotsHands) {
  const auto scene = DefaultScene();
  struct Finger {
    const char* joint;
    const char* tip_link;
  };
  struct Hand {
    const char* robot;
    std::vector<Finger> fingers;
    const char* spread_joint;
  };
  const Hand hands[] = {{"human",
                         {{"r_thumb_flex1", "r_thumb_3"}, {"r_index_flex1", "r_index_3"}, {"r_middle_flex1", "r_middle_3"}},
                         nullptr},
                        {"jido2",
                         {{"bh_finger_1_med_joint", "bh_finger_1_dist"},
                          {"bh_finger_2_med_joint", "bh_finger_2_dist"},
                          {"bh_finger_3_med_joint", "bh_finger_3_dist"}},
                         "bh_spread"}};
  for (const Hand& hd : hands) {
    SCOPED_TRACE(hd.robot);
    const robot::RobotModel& model = scene->robots()[scene->GetRobot(hd.robot)].model();
    const HandModel hand = MakeHandModel(model);
    ASSERT_EQ(hand.multi.fingers.size(), hd.fingers.size());
    EXPECT_TRUE(hand.X_HT.isApprox(Isometry3d::Identity(), 0.0));
    robot::RobotData data(model);
    const std::optional<int> spread_q = hd.spread_joint ? model.FindQ(hd.spread_joint) : std::nullopt;
    for (const double spread : {0.0, 0.7, 2.0}) {
      if (!spread_q && spread != 0.0) continue;
      for (const double a : {0.0, 0.1, 0.37, 0.5, 0.81, 1.0}) {
        Eigen::VectorXd q = model.NeutralConfiguration();
        if (spread_q) q[*spread_q] = spread;
        MultiFingerContacts mf;
        mf.num_fingers = static_cast<int>(hd.fingers.size());
        mf.spread = spread;
        mf.X_OH = Isometry3d::Identity();
        for (std::size_t i = 0; i < hd.fingers.size(); ++i) {
          const int qi = *model.FindQ(hd.fingers[i].joint);
          const double lo = model.q_lower()[qi], hi = model.q_upper()[qi];
          const double open = std::abs(lo) <= std::abs(hi) ? lo : hi;
          const double closed = std::abs(lo) <= std::abs(hi) ? hi : lo;
          q[qi] = open + a * (closed - open);
        }
        robot::CalcForwardKinematics(model, q, data);
        const Isometry3d X_TW = robot::CalcToolPose(model, data).inverse();
        for (std::size_t i = 0; i < hd.fingers.size(); ++i) {
          const Finger& fd = hd.fingers[i];
          const auto it = std::find_if(hand.multi.fingers.begin(), hand.multi.fingers.end(),
                                       [&](const CoupledFinger& f) { return f.name == fd.joint; });
          ASSERT_NE(it, hand.multi.fingers.end()) << fd.joint;
          const auto fi = static_cast<std::size_t>(it - hand.multi.fingers.begin());
          const int qi = *model.FindQ(fd.joint);
          const int tip_link = model.GetLink(fd.tip_link, "test");
          const robot::CollisionShape* sphere = nullptr;
          for (const robot::CollisionShape& c : model.links()[static_cast<std::size_t>(tip_link)].collisions) {
            if (c.type == robot::ShapeType::kSphere) sphere = &c;
          }
          ASSERT_NE(sphere, nullptr) << fd.tip_link;
          EXPECT_NEAR(it->tip_radius, sphere->size.x(), 1e-12) << fd.joint;
          const Vector3d p_T = X_TW * (data.X_WL[static_cast<std::size_t>(tip_link)] * sphere->X_LG).translation();
          const double lo = model.q_lower()[qi], hi = model.q_upper()[qi];
          const double theta = std::abs(lo) <= std::abs(hi) ? q[qi] : -q[qi];  // grows from open (nearest 0)
          EXPECT_GT(it->theta_closed, it->theta_open) << fd.joint;
          EXPECT_NEAR(it->theta_closed - it->theta_open, model.q_upper()[qi] - model.q_lower()[qi], 1e-12);
          const Vector3d m_T = CalcFingertip(*it, theta, spread);
          EXPECT_LT((m_T - p_T).norm(), 1e-9) << fd.joint << " a " << a << " spread " << spread << ": model "
                                              << m_T.transpose() << " robot " << p_T.transpose();
          mf.theta[fi] = theta;
          mf.tips[fi] = m_T;
        }
        // Every robot hand shape in the hand body, the fingertip spheres as fingertips.
        HandBody body;
        BuildMultiFingerBody(hand.multi, mf, hand.palm_size, hand.palm_thickness, body);
        int robot_shapes = 0;
        for (const std::string& name : model.description().end_effector.links) {
          const int l = model.GetLink(name, "test");
          for (const robot::CollisionShape& c : model.links()[static_cast<std::size_t>(l)].collisions) {
            ++robot_shapes;
            const Isometry3d X_TS = X_TW * data.X_WL[static_cast<std::size_t>(l)] * c.X_LG;
            const bool found = std::any_of(body.primitives.begin(), body.primitives.begin() + body.count,
                                           [&](const HandPrimitive& p) {
              if ((p.X_OP.translation() - X_TS.translation()).norm() > 1e-9) return false;
              switch (c.type) {
                case robot::ShapeType::kSphere:
                  return p.kind == HandPrimitive::Kind::kSphere && std::abs(p.radius - c.size.x()) < 1e-12;
                case robot::ShapeType::kBox:
                  return p.kind == HandPrimitive::Kind::kBox && (p.size - c.size).norm() < 1e-12 &&
                         (p.X_OP.linear() - X_TS.linear()).norm() < 1e-9;
                case robot::ShapeType::kCylinder:  // the box round it
                  return p.kind == HandPrimitive::Kind::kBox &&
                         (p.size - Vector3d(2 * c.size.x(), 2 * c.size.x(), c.size.y())).norm() < 1e-12 &&
                         p.X_OP.linear().col(2).cross(X_TS.linear().col(2)).norm() < 1e-9;
                case robot::ShapeType::kMesh: return false;
              }
              return false;
            });
            EXPECT_TRUE(found) << "shape of " << name << " at a " << a << " spread " << spread;
          }
        }
        EXPECT_EQ(body.count, robot_shapes);
      }
    }
  }
  // The BH8's medial links stand along the palm normal when open (the 3 mm knuckle offset of
  // bhand_model.URDF tilts the line to the next joint by 0.043 rad).
  const HandModel bh = MakeHandModel(scene->robots()[scene->GetRobot("jido2")].model());
  for (const CoupledFinger& f : bh.multi.fingers) {
    EXPECT_LT(std::abs(f.offset[0] + f.gain[0] * f.theta_open), 0.05) << f.name;
  }
}

// jido2's BH8 opens its straight fingers about 7 cm apart (tip surfaces): it takes the 7 cm glass
// with its fingertips, the palm standing off (not the 8 cm mug, which the open hand cannot straddle).
TEST(RobotGraspTest, JidoBarrettGraspsTheGlass) {
  const auto scene = DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido2");
  const int o = scene->GetObject("glass");
  GraspPlannerOptions opt;
  opt.max_grasps = 1;
  const RobotGraspResult res = PlanRobotGrasps(*scene, state, r, o, opt);
  ASSERT_EQ(res.status, GraspPlanStatus::kOk) << res.reason;
  for (const RobotGrasp& g : res.grasps) ExpectValidRobotGrasp(*scene, state, r, o, g);
}

// The human model (numeric 7-DOF arm, human_hand) reaches over the living-room table: its base
// is drawn where the shoulder lies in the wrist point's shell, and the wrist joints are the
// arm's, not fingers (they must not move when the fingers close).
TEST(RobotGraspTest, HumanGraspsTheGlassAndTheMugOnTheLivingTable) {
  const auto scene = DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("human");
  const robot::RobotModel& model = scene->robots()[r].model();
  for (const char* name : {"glass", "mug"}) {
    SCOPED_TRACE(name);
    const int o = scene->GetObject(name);
    GraspPlannerOptions opt;
    opt.max_grasps = 1;
    const RobotGraspResult res = PlanRobotGrasps(*scene, state, r, o, opt);
    ASSERT_EQ(res.status, GraspPlanStatus::kOk) << res.reason;
    ASSERT_EQ(res.grasps.size(), 1u);
    const RobotGrasp& g = res.grasps[0];
    ExpectValidRobotGrasp(*scene, state, r, o, g);
    // The fingers closed from open onto the glass: every finger flexion moved off its open value.
    for (const char* f : {"r_thumb_flex1", "r_index_flex1", "r_middle_flex1"}) {
      EXPECT_GT(g.q[*model.FindQ(f)], model.q_lower()[*model.FindQ(f)] + 1e-3) << f;
    }
    // Standing clear of the table: the base (pelvis) outside the table top's footprint.
    const double x = g.q[0], y = g.q[1];
    EXPECT_FALSE(x > 0.9 && x < 2.1 && y > 1.6 && y < 2.4) << x << " " << y;
  }
}

// Where the open hand collides at the grasp pose (the human's fingers in the bowl round the
// banana), the fingers start closing from the most open pre-shape that is free.
TEST(RobotGraspTest, PreshapedHandGraspsTheBananaInTheBowl) {
  const auto scene = DefaultScene();
  const scene::SceneState state(*scene);
  const std::pair<const char*, const char*> cases[] = {{"human", "banana"}};
  for (const auto& [robot, object] : cases) {
    SCOPED_TRACE(std::string(robot) + "/" + object);
    const int r = scene->GetRobot(robot);
    const int o = scene->GetObject(object);
    GraspPlannerOptions opt;
    opt.max_grasps = 1;
    const RobotGraspResult res = PlanRobotGrasps(*scene, state, r, o, opt);
    ASSERT_EQ(res.status, GraspPlanStatus::kOk) << res.reason;
    ASSERT_EQ(res.grasps.size(), 1u);
    EXPECT_GE(res.robot_stats.preshaped, 1);
    ExpectValidRobotGrasp(*scene, state, r, o, res.grasps[0]);
  }
}

TEST(RobotGraspTest, HumanGraspsAreDeterministic) {
  const auto scene = DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("human");
  const int o = scene->GetObject("mug");
  GraspPlannerOptions opt;
  opt.max_grasps = 1;
  const RobotGraspResult a = PlanRobotGrasps(*scene, state, r, o, opt);
  const RobotGraspResult b = PlanRobotGrasps(*scene, state, r, o, opt);
  ASSERT_EQ(a.status, GraspPlanStatus::kOk) << a.reason;
  ASSERT_EQ(b.grasps.size(), a.grasps.size());
  EXPECT_EQ(a.grasps[0].q, b.grasps[0].q);
}

// Fingertip placement splits the colliding step first either side of where the hand stage's
// fingertips are reached: jido's fingers must end where the plain closing (24 steps from open,
// then halving the colliding step to 1e-6) ends them, within the 1e-6 tolerance, free of
// collision and touching (a little more than 1e-6 further closed, the robot collides), on every
// object of the default scene.
TEST(RobotGraspTest, JidoFingersEndWherePlainClosingEndsThem) {
  const auto scene = DefaultScene();
  const scene::SceneState state(*scene);
  const int r = scene->GetRobot("jido");
  const robot::RobotModel& model = scene->robots()[r].model();
  const int finger = *model.FindQ("gripper_joint");
  const double open = model.q_upper()[finger], closed = model.q_lower()[finger];
  scene::CollisionData cd(*scene);
  int compared = 0;
  for (const char* name : {"box", "bottle", "mug", "glass", "book", "banana"}) {
    const int o = scene->GetObject(name);
    GraspPlannerOptions opt;
    opt.max_grasps = 30;
    const RobotGraspResult res = PlanRobotGrasps(*scene, state, r, o, opt);
    ASSERT_EQ(res.status, GraspPlanStatus::kOk) << name << ": " << res.reason;
    for (const RobotGrasp& g : res.grasps) {
      Eigen::VectorXd q = g.q;
      EXPECT_FALSE(scene::IsInCollision(*scene, state, r, q, cd)) << name << " candidate " << g.grasp.candidate;
      q[finger] = g.q[finger] - 1.01e-6;
      EXPECT_TRUE(scene::IsInCollision(*scene, state, r, q, cd)) << name << " candidate " << g.grasp.candidate;
      q[finger] = open;
      if (scene::IsInCollision(*scene, state, r, q, cd)) continue;  // pre-shaped: closing started elsewhere
      // The plain closing, the rest of the robot fixed (and free of collision at q).
      double lo = open, hi = open;
      for (int k = 1; k <= 24; ++k) {
        q[finger] = open + (closed - open) * k / 24;
        if (!scene::IsInCollision(*scene, state, r, q, cd)) {
          lo = q[finger];
          continue;
        }
        hi = q[finger];
        break;
      }
      ASSERT_NE(hi, open) << name << " candidate " << g.grasp.candidate;
      while (std::abs(hi - lo) > 1e-6) {
        q[finger] = 0.5 * (lo + hi);
        (scene::IsInCollision(*scene, state, r, q, cd) ? hi : lo) = q[finger];
      }
      EXPECT_NEAR(g.q[finger], lo, 1e-6) << name << " candidate " << g.grasp.candidate;
      ++compared;
    }
  }
  EXPECT_GT(compared, 100);
}

}  // namespace
}  // namespace imap::grasp
