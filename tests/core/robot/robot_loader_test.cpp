#include "core/robot/robot_loader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "core/common/check.h"
#include "robot_test_util.h"

namespace imap::robot {
namespace {

using ::testing::HasSubstr;
using testing::LoadBundled;
using testing::RobotsDir;

std::string Wrap(const std::string& body) { return "<?xml version=\"1.0\"?><robot name=\"r\">" + body + "</robot>"; }

TEST(RobotLoaderTest, JidoHasTopologicalArraysAndConfigLayout) {
  const auto jido = LoadBundled("jido");
  EXPECT_EQ(jido->name(), "jido");
  EXPECT_EQ(jido->num_links(), 11);
  EXPECT_EQ(jido->num_joints(), 10);
  // 3 base + 6 arm + 1 gripper (the second finger mimics the first).
  ASSERT_EQ(jido->num_q(), 10);
  EXPECT_EQ(jido->q_name(0), "base_x");
  EXPECT_EQ(jido->q_name(2), "base_yaw");
  EXPECT_EQ(jido->q_name(3), "arm_joint1");
  EXPECT_EQ(jido->q_name(9), "gripper_joint");
  EXPECT_EQ(jido->FindQ("arm_joint6"), 8);
  EXPECT_FALSE(jido->FindQ("gripper_joint_mimic").has_value());
  for (int j = 0; j < jido->num_joints(); ++j) {
    EXPECT_EQ(jido->joints()[static_cast<std::size_t>(j)].child_link, j + 1);
    EXPECT_LT(jido->joints()[static_cast<std::size_t>(j)].parent_link, j + 1);
  }
  EXPECT_NEAR(jido->q_lower()[3], -177.0 * M_PI / 180.0, 1e-9);
  EXPECT_NEAR(jido->q_upper()[4], 94.0 * M_PI / 180.0, 1e-9);
  const int mimic = *jido->FindJoint("gripper_joint_mimic");
  EXPECT_EQ(jido->joints()[static_cast<std::size_t>(mimic)].mimic_q_index, 9);
  EXPECT_EQ(jido->description().base.type, BaseType::kDifferential);
  EXPECT_EQ(jido->description().arm.ik, IkKind::kAnalyticSphericalWrist);
  const auto& g = std::get<Gripper3Params>(jido->description().end_effector.params);
  EXPECT_DOUBLE_EQ(g.tip_radius, 0.01);
  EXPECT_DOUBLE_EQ(g.tip_spacing, 0.04);
  EXPECT_DOUBLE_EQ(g.max_opening, 0.10);
}

TEST(RobotLoaderTest, BarrettModelCarriesBh8LinkLengthsAndCoupling) {
  const auto bh = LoadBundled("jido_barrett");
  const auto& p = std::get<BarrettParams>(bh->description().end_effector.params);
  EXPECT_DOUBLE_EQ(p.inner_link_length, 0.069936);  // bhand_model.URDF finger_1_dist_joint origin
  EXPECT_NEAR(p.coupling, 0.785 / 2.44, 1e-12);
  EXPECT_DOUBLE_EQ(p.spread_max, 3.141);
  // 3 base + 6 arm + spread + 3 inner joints = 13 entries (finger 1 spread and distals mimic).
  EXPECT_EQ(bh->num_q(), 13);
  const int dist = *bh->FindJoint("bh_finger_3_dist_joint");
  const Joint& j = bh->joints()[static_cast<std::size_t>(dist)];
  EXPECT_EQ(j.mimic_q_index, *bh->FindQ("bh_finger_3_med_joint"));
  EXPECT_NEAR(j.mimic_multiplier, 0.785 / 2.44, 1e-9);
}

TEST(RobotLoaderTest, HumanHandMimicChainsComposeTheThesisCouplings) {
  const auto human = LoadBundled("human");
  EXPECT_EQ(human->description().base.type, BaseType::kHolonomic);
  const auto& hand = std::get<HumanHandParams>(human->description().end_effector.params);
  EXPECT_EQ(hand.fingers.size(), 3u);  // thumb, index, middle (thesis 3.7.1)
  // theta4 = 2/3 theta3 = 2/3 tau theta2: flex3 mimics flex1 through flex2.
  const Joint& j = human->joints()[static_cast<std::size_t>(*human->FindJoint("r_index_flex3"))];
  EXPECT_EQ(j.mimic_q_index, *human->FindQ("r_index_flex1"));
  EXPECT_NEAR(j.mimic_multiplier, 2.0 / 3.0 * 1.0, 1e-9);
  // 7 arm joints in the arm chain.
  int arm = 0;
  for (const char* n : {"r_shoulder_flexion", "r_shoulder_abduction", "r_shoulder_rotation", "r_elbow",
                               "r_forearm_rotation", "r_wrist_flexion", "r_wrist_deviation"}) {
    arm += human->FindQ(n).has_value();
  }
  EXPECT_EQ(arm, 7);
}

TEST(RobotLoaderTest, HashIsStableAndDistinguishesModels) {
  EXPECT_EQ(LoadBundled("jido")->hash(), LoadBundled("jido")->hash());
  EXPECT_NE(LoadBundled("jido")->hash(), LoadBundled("jido_barrett")->hash());
}

TEST(RobotLoaderTest, MalformedXmlIsAnIoErrorNamingTheSource) {
  try {
    LoadUrdfFromString("<robot name='x'><link name='a'>", ".", {}, {}, "broken.urdf");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("broken.urdf"));
    EXPECT_THAT(e.what(), HasSubstr("not well-formed"));
  }
}

// A malformed number would make urdfdom drop the element silently (a collision shape lost) or
// the model, leaking what it parsed: refused first, naming the line and the attribute.
TEST(RobotLoaderTest, AMalformedNumberIsRefusedNamingTheAttribute) {
  auto message = [](const std::string& xml) {
    try {
      LoadUrdfFromString(xml, ".", {}, {}, "bad.urdf");
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(loaded)");
  };
  EXPECT_THAT(message(Wrap("<link name='a'><collision><origin xyz='0 ` 1'/><geometry><box size='1 1 1'/></geometry>"
                           "</collision></link>")),
              HasSubstr("bad.urdf': line 1: <origin xyz> must be 3 finite numbers"));
  EXPECT_THAT(message(Wrap("<link name='a'><collision><geometry><box size='1 1'/></geometry></collision></link>")),
              HasSubstr("<box size> must be 3 finite numbers"));
  EXPECT_THAT(message(Wrap("<link name='a'><collision><geometry><cylinder radius='nan' length='1'/></geometry>"
                           "</collision></link>")),
              HasSubstr("<cylinder radius> must be 1 finite number"));
  EXPECT_THAT(message(Wrap("<link name='a'/><link name='b'/><joint name='j' type='revolute'><parent link='a'/>"
                           "<child link='b'/><limit lower='-1' upper='1e999' effort='1' velocity='1'/></joint>")),
              HasSubstr("<limit upper> must be 1 finite number"));
  EXPECT_EQ(message(Wrap("<link name='a'><collision><origin xyz=' 0 0  1 '/><geometry><box size='1 1 1'/></geometry>"
                         "</collision></link>")),
            "(loaded)");
}

// urdfdom skips a <collision> it cannot read and loads the link without it: refused.
TEST(RobotLoaderTest, ACollisionUrdfdomCannotReadIsRefusedNotDropped) {
  try {
    LoadUrdfFromString(Wrap("<link name='a'><collision><geometry><box size='1 1 1'/></geometry></collision>"
                            "<collision><gaometry><box size='1 1 1'/></gaometry></collision></link>"),
                       ".", {}, {}, "typo.urdf");
    FAIL() << "loaded without the second collision";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("URDF 'typo.urdf': link 'a': 1 of its 2 <collision> elements cannot be read"));
  }
}

// TinyXML 2.6 reads past its buffer on some malformed UTF-8 in names (the urdf fuzzer's finding,
// tests/fuzz/crashes/urdf): such text is refused before it is parsed.
TEST(RobotLoaderTest, TextThatIsNotUtf8IsRefusedBeforeParsing) {
  auto message = [](const std::string& xml) {
    try {
      LoadUrdfFromString(xml, ".", {}, {}, "bad.urdf");
    } catch (const IoError& e) {
      return std::string(e.what());
    }
    return std::string("(loaded)");
  };
  EXPECT_THAT(message("<?xml version=\"1.0\"?><robot name=\"\xff\xff\xff\xffr\"><link name=\"a\"/></robot>"),
              HasSubstr("bad.urdf': not UTF-8 text (malformed byte at offset 34)"));
  for (const char* bad : {"\xc0\xaf", "\xed\xa0\x80", "\xf4\x90\x80\x80", "\xe2\x82", "\x80"}) {
    EXPECT_THAT(message(Wrap(std::string("<link name='a") + bad + "'/>")), HasSubstr("not UTF-8 text")) << bad;
  }
  // Well-formed multi-byte names pass (2, 3 and 4 bytes).
  EXPECT_EQ(message(Wrap("<link name='b\xc3\xa9\xe2\x82\xac\xf0\x9f\xa4\x96'/>")), "(loaded)");
}

TEST(RobotLoaderTest, RevoluteJointWithoutLimitNamesTheJoint) {
  const std::string xml = Wrap(
      "<link name='a'/><link name='b'/><joint name='elbow' type='revolute'><parent link='a'/>"
      "<child link='b'/><axis xyz='0 0 1'/></joint>");
  try {
    LoadUrdfFromString(xml, ".", {}, {}, "nolimit.urdf");
    FAIL() << "expected InvalidArgument";
  } catch (const InvalidArgument& e) {
    EXPECT_THAT(e.what(), HasSubstr("joint 'elbow' is revolute but has no <limit>"));
    EXPECT_THAT(e.what(), HasSubstr("nolimit.urdf"));
  }
}

TEST(RobotLoaderTest, MissingMeshNamesLinkAndFile) {
  const std::string xml = Wrap(
      "<link name='hand'><collision><geometry><mesh filename='package://nowhere/m.stl'/></geometry>"
      "</collision></link>");
  try {
    LoadUrdfFromString(xml, ".", PackageMap{"/nonexistent_root", {}}, {}, "mesh.urdf");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("link 'hand'"));
    EXPECT_THAT(e.what(), HasSubstr("/nonexistent_root/nowhere/m.stl"));
  }
}

TEST(RobotLoaderTest, ResolvesPackageRelativeAndFileUris) {
  const PackageMap pm{"/root", {{"pkg", "/elsewhere/pkg"}}};
  EXPECT_EQ(ResolveUri("package://pkg/meshes/a.stl", "/u", pm), "/elsewhere/pkg/meshes/a.stl");
  EXPECT_EQ(ResolveUri("package://other/a.stl", "/u", pm), "/root/other/a.stl");
  EXPECT_EQ(ResolveUri("meshes/a.stl", "/u", pm), "/u/meshes/a.stl");
  EXPECT_EQ(ResolveUri("file:///abs/a.stl", "/u", pm), "/abs/a.stl");
  EXPECT_THROW(ResolveUri("http://x/a.stl", "/u", pm), InvalidArgument);
  EXPECT_THROW(ResolveUri("", "/u", pm), InvalidArgument);
}

TEST(RobotLoaderTest, PrimitiveShapesAndMimicFromXml) {
  const std::string xml = Wrap(
      "<link name='a'><collision><origin xyz='0 0 1'/><geometry><box size='1 2 3'/></geometry></collision></link>"
      "<link name='b'><collision><geometry><cylinder radius='0.5' length='2'/></geometry></collision></link>"
      "<link name='c'><collision><geometry><sphere radius='0.25'/></geometry></collision></link>"
      "<joint name='j1' type='prismatic'><parent link='a'/><child link='b'/><axis xyz='0 0 2'/>"
      "<limit lower='0' upper='1' effort='1' velocity='1'/></joint>"
      "<joint name='j2' type='continuous'><parent link='b'/><child link='c'/><axis xyz='1 0 0'/>"
      "<mimic joint='j1' multiplier='2' offset='0.5'/></joint>");
  const RobotModel m = LoadUrdfFromString(xml, ".", {});
  ASSERT_EQ(m.num_links(), 3);
  EXPECT_EQ(m.links()[0].collisions[0].type, ShapeType::kBox);
  EXPECT_TRUE(m.links()[0].collisions[0].size.isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_DOUBLE_EQ(m.links()[0].collisions[0].X_LG.translation().z(), 1.0);
  EXPECT_EQ(m.links()[1].collisions[0].type, ShapeType::kCylinder);
  EXPECT_EQ(m.links()[2].collisions[0].type, ShapeType::kSphere);
  EXPECT_TRUE(m.joints()[0].axis_J.isApprox(Eigen::Vector3d::UnitZ()));  // normalised
  EXPECT_EQ(m.num_q(), 1);
  EXPECT_EQ(m.joints()[1].mimic_q_index, 0);
  EXPECT_DOUBLE_EQ(m.joints()[1].mimic_offset, 0.5);
}

TEST(RobotLoaderTest, SidecarErrorsNameTheField) {
  auto parse = [](const char* text) { return ParseRobotDescription(nlohmann::json::parse(text), "side.json"); };
  EXPECT_THAT([&] { parse(R"({"end_effector": {"type": "gripper3", "links": [], "tip_radius": -1,
                               "tip_spacing": 0.04, "opening": [0, 0.1]}})"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("side.json: end_effector.tip_radius must be > 0, got -1")));
  EXPECT_THAT([&] { parse(R"({"base": {"type": "legs"}})"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("base.type must be fixed, holonomic or differential")));
  EXPECT_THAT([&] { parse(R"({"arm": {"base_link": "a"}})"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("side.json: arm.tip_link is required")));
  EXPECT_THAT([&] { parse(R"({"base": {"type": "holonomic", "x": [1, -1]}})"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("base.x must be [lower, upper]")));
}

TEST(RobotLoaderTest, SidecarLinkNotInUrdfIsRejected) {
  RobotDescription d;
  d.arm.base_link = "a";
  d.arm.tip_link = "nope";
  const std::string xml = Wrap("<link name='a'/>");
  EXPECT_THAT([&] { LoadUrdfFromString(xml, ".", {}, d); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("sidecar arm.tip_link: no link named 'nope'")));
}

TEST(RobotLoaderTest, MissingSidecarFileIsIoError) {
  EXPECT_THAT([] { LoadRobot("/nonexistent/robot.json", {}); },
              ::testing::ThrowsMessage<IoError>(HasSubstr("/nonexistent/robot.json")));
}

TEST(RobotLoaderTest, CheckConfigurationNamesSizeAndEntry) {
  const auto jido = LoadBundled("jido");
  EXPECT_THAT([&] { jido->CheckConfiguration(Eigen::VectorXd::Zero(3), "q"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("must have 10 entries, got 3")));
  Eigen::VectorXd q = jido->NeutralConfiguration();
  q[4] = std::nan("");
  EXPECT_THAT([&] { jido->CheckConfiguration(q, "q"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("'arm_joint2' is not finite")));
}

}  // namespace
}  // namespace imap::robot

namespace imap::robot {
namespace {

TEST(RobotModelTest, NamedConfigurationsRoundTrip) {
  const auto jido = testing::LoadBundled("jido");
  const Eigen::VectorXd q = ConfigurationFromNamed(*jido, {{"base_x", 1.5}, {"arm_joint3", 0.7}});
  EXPECT_DOUBLE_EQ(q[0], 1.5);
  EXPECT_DOUBLE_EQ(q[*jido->FindQ("arm_joint3")], 0.7);
  EXPECT_DOUBLE_EQ(q[*jido->FindQ("arm_joint2")], 0.0);
  const auto named = NamedConfiguration(*jido, q);
  ASSERT_EQ(named.size(), 10u);
  EXPECT_EQ(named[5].first, "arm_joint3");
  EXPECT_EQ(ConfigurationFromNamed(*jido, named), q);
  EXPECT_THAT([&] { ConfigurationFromNamed(*jido, {{"elbow", 0.1}}); },
              ::testing::ThrowsMessage<InvalidArgument>(::testing::HasSubstr("no configuration entry 'elbow'")));
  EXPECT_THAT([&] { ConfigurationFromNamed(*jido, {{"gripper_joint", 0.2}}); },
              ::testing::ThrowsMessage<InvalidArgument>(::testing::HasSubstr("'gripper_joint' = 0.2 is outside [0, 0.05]")));
}


TEST(RobotLoaderTest, ConfinedLoadingRefusesFilesOutsideTheRootBeforeReadingThem) {
  const std::filesystem::path models = RobotsDir().parent_path();
  const PackageMap confined{models, {}, models};
  EXPECT_EQ(LoadRobot(RobotsDir() / "jido.json", confined)->name(), "jido");
  for (const std::filesystem::path& sidecar :
       {std::filesystem::path("/etc/passwd"), std::filesystem::path("/proc/self/environ"), RobotsDir() / ".." / ".." / ".." / "CMakeLists.txt"}) {
    try {
      LoadRobot(sidecar, confined);
      ADD_FAILURE() << sidecar << " was read";
    } catch (const InvalidArgument& e) {
      EXPECT_THAT(e.what(), HasSubstr("resolves outside its root folder")) << sidecar;
      EXPECT_THAT(e.what(), ::testing::Not(HasSubstr("root:"))) << sidecar;
    }
  }
  // A URDF's mesh reference that leaves the root is refused, however spelt.
  for (const std::string& mesh : {std::string("file:///etc/passwd"), std::string("/etc/passwd"),
                                 std::string("package://robots/../../../../etc/passwd")}) {
    EXPECT_THAT(
        [&] {
          LoadUrdfFromString(Wrap("<link name='a'><collision><geometry><mesh filename='" + mesh +
                                  "'/></geometry></collision></link>"),
                             RobotsDir(), confined, {}, "m.urdf");
        },
        ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("link 'a': mesh")))
        << mesh;
  }
}

}  // namespace
}  // namespace imap::robot
