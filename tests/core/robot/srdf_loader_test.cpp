// Robots loaded from URDF + SRDF + a sidecar naming what the SRDF lacks: the arm chain from a
// group, the hand's links from the end-effector's group, open / closed from group states,
// disabled pairs, the base from the virtual joint, passive joints.

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "core/common/check.h"
#include "core/robot/srdf.h"
#include "robot_test_util.h"

namespace imap::robot {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Pair;

/// A folder under the system temp directory, removed with the object.
class TempDir {
 public:
  explicit TempDir(const std::string& name)
      : path_(std::filesystem::temp_directory_path() /
              (std::string("imap-srdf-") + name + "-" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }
  void Write(const std::string& name, const std::string& text) const { std::ofstream(path_ / name) << text; }

 private:
  std::filesystem::path path_;
};

std::string Box(double s) {
  return fmt::format("<collision><geometry><box size='{} {} {}'/></geometry></collision>", s, s, s);
}

/// Base, a 2-joint arm (j1, j2) to l2, a hand with two prismatic fingers (f2 mimics f1) and a
/// passive caster wheel on the base.
std::string ToyUrdf() {
  const std::string limit = "<limit lower='-2' upper='2' effort='1' velocity='1'/>";
  const std::string finger_limit = "<limit lower='0' upper='0.04' effort='1' velocity='1'/>";
  return "<?xml version='1.0'?><robot name='toy'>"
         "<link name='base'>" + Box(0.2) + "</link>"
         "<joint name='j1' type='revolute'><parent link='base'/><child link='l1'/><origin xyz='0 0 0.2'/>"
         "<axis xyz='0 0 1'/>" + limit + "</joint>"
         "<link name='l1'>" + Box(0.05) + "</link>"
         "<joint name='j2' type='revolute'><parent link='l1'/><child link='l2'/><origin xyz='0 0 0.3'/>"
         "<axis xyz='0 1 0'/>" + limit + "</joint>"
         "<link name='l2'>" + Box(0.05) + "</link>"
         "<joint name='hand_joint' type='fixed'><parent link='l2'/><child link='hand'/><origin xyz='0 0 0.2'/></joint>"
         "<link name='hand'>" + Box(0.04) + "</link>"
         "<joint name='f1' type='prismatic'><parent link='hand'/><child link='finger1'/><origin xyz='0 0 0.05'/>"
         "<axis xyz='0 1 0'/>" + finger_limit + "</joint>"
         "<link name='finger1'>" + Box(0.01) + "</link>"
         "<joint name='f2' type='prismatic'><parent link='hand'/><child link='finger2'/><origin xyz='0 0 0.05'/>"
         "<axis xyz='0 -1 0'/>" + finger_limit + "<mimic joint='f1'/></joint>"
         "<link name='finger2'>" + Box(0.01) + "</link>"
         "<joint name='caster' type='continuous'><parent link='base'/><child link='wheel'/><origin xyz='0.1 0 0'/>"
         "<axis xyz='0 1 0'/></joint>"
         "<link name='wheel'>" + Box(0.02) + "</link>"
         "</robot>";
}

std::string ToySrdf(const std::string& virtual_joint_type) {
  return "<?xml version='1.0'?>\n<robot name='toy'>\n"
         "<group name='arm'><chain base_link='base' tip_link='l2'/></group>\n"
         "<group name='gripper'><link name='hand'/><joint name='f1'/><joint name='f2'/></group>\n"
         "<group_state name='open' group='gripper'><joint name='f1' value='0.04'/><joint name='f2' value='0.04'/>"
         "</group_state>\n"
         "<group_state name='shut' group='gripper'><joint name='f1' value='0'/></group_state>\n"
         "<group_state name='wide' group='gripper'><joint name='f1' value='0.04'/><joint name='f2' value='0.01'/>"
         "</group_state>\n"
         "<group_state name='up' group='arm'><joint name='j1' value='0'/><joint name='j2' value='0.5'/></group_state>\n"
         "<end_effector name='ee' parent_link='l2' group='gripper' parent_group='arm'/>\n"
         "<virtual_joint name='vj' type='" + virtual_joint_type + "' parent_frame='world' child_link='base'/>\n"
         "<disable_collisions link1='base' link2='l2' reason='Never'/>\n"
         "<disable_collisions link1='finger1' link2='finger2' reason='Default'/>\n"
         "<passive_joint name='caster'/>\n"
         "<group name='arm_joints'><joint name='j1'/><joint name='j2'/></group>\n"
         "<group name='arm_links'><link name='l1'/><link name='l2'/></group>\n"
         "<group name='two_chains'><chain base_link='base' tip_link='l1'/><chain base_link='l1' tip_link='l2'/></group>\n"
         "</robot>\n";
}

nlohmann::json ToySidecar() {
  return nlohmann::json::parse(R"({
    "urdf": "toy.urdf", "srdf": "toy.srdf", "arm": {"group": "arm"},
    "end_effector": {"type": "gripper3", "tip_radius": 0.01, "tip_spacing": 0.02, "opening": [0, 0.08],
                     "open": "open", "closed": "shut"}})");
}

/// Writes toy.urdf, toy.srdf (virtual joint `vj`) and toy.json (`sidecar`) and loads them
/// confined to the folder.
std::shared_ptr<const RobotModel> LoadToy(const TempDir& dir, const nlohmann::json& sidecar,
                                          const std::string& vj = "fixed") {
  dir.Write("toy.urdf", ToyUrdf());
  dir.Write("toy.srdf", ToySrdf(vj));
  dir.Write("toy.json", sidecar.dump());
  return LoadRobot(dir.path() / "toy.json", PackageMap{dir.path(), {}, dir.path()});
}

TEST(SrdfLoaderTest, SidecarTakesArmHandPosturesPairsBaseAndPassiveJointsFromTheSrdf) {
  const TempDir dir("toy");
  const auto m = LoadToy(dir, ToySidecar());
  const RobotDescription& d = m->description();
  EXPECT_EQ(d.arm.base_link, "base");
  EXPECT_EQ(d.arm.tip_link, "l2");
  EXPECT_EQ(d.tool.link, "l2");
  // The gripper group: its link, then its joints' child links.
  EXPECT_THAT(d.end_effector.links, ElementsAre("hand", "finger1", "finger2"));
  EXPECT_EQ(d.base.type, BaseType::kFixed);
  EXPECT_EQ(m->num_base_q(), 0);
  const int f1 = *m->FindQ("f1");
  // f2 mimics f1: it has no entry, and its value agrees.
  EXPECT_THAT(m->open_hand(), ElementsAre(Pair(f1, 0.04)));
  EXPECT_THAT(m->closed_hand(), ElementsAre(Pair(f1, 0.0)));
  EXPECT_THAT(d.srdf_disabled_collisions, ElementsAre(Pair("base", "l2"), Pair("finger1", "finger2")));
  EXPECT_TRUE(d.disabled_collisions.empty());
  EXPECT_THAT(d.passive_joints, ElementsAre("caster"));
  EXPECT_THAT(m->passive_q(), ElementsAre(*m->FindQ("caster")));
  EXPECT_TRUE(m->IsPassiveQ(*m->FindQ("caster")));
  EXPECT_FALSE(m->IsPassiveQ(f1));

  Eigen::VectorXd q = m->NeutralConfiguration();
  EXPECT_FALSE(HasPosture(m->open_hand(), q));
  ApplyPosture(m->open_hand(), q);
  EXPECT_DOUBLE_EQ(q[f1], 0.04);
  EXPECT_TRUE(HasPosture(m->open_hand(), q));
  EXPECT_FALSE(HasPosture(m->closed_hand(), q));
}

TEST(SrdfLoaderTest, ArmGroupOfJointsOrLinksIsTheChainThroughThem) {
  const TempDir dir("chain");
  nlohmann::json s = ToySidecar();
  s["arm"]["group"] = "arm_joints";  // from the parent of the first joint to the child of the last
  const auto by_joints = LoadToy(dir, s);
  EXPECT_EQ(by_joints->description().arm.base_link, "base");
  EXPECT_EQ(by_joints->description().arm.tip_link, "l2");
  s["arm"]["group"] = "arm_links";
  const auto by_links = LoadToy(dir, s);
  EXPECT_EQ(by_links->description().arm.base_link, "l1");
  EXPECT_EQ(by_links->description().arm.tip_link, "l2");
}

TEST(SrdfLoaderTest, PlanarVirtualJointIsAHolonomicBaseAndFloatingNeedsTheSidecarBase) {
  const TempDir dir("base");
  const auto planar = LoadToy(dir, ToySidecar(), "planar");
  EXPECT_EQ(planar->description().base.type, BaseType::kHolonomic);
  EXPECT_EQ(planar->num_base_q(), 3);
  EXPECT_THAT([&] { LoadToy(dir, ToySidecar(), "floating"); },
              ::testing::ThrowsMessage<InvalidArgument>(
                  HasSubstr("SRDF 'toy.srdf': line 10: <virtual_joint> 'vj' is floating: IMAP bases are fixed or "
                            "planar (x, y, yaw); give the sidecar a \"base\"")));
  nlohmann::json sidecar = ToySidecar();
  sidecar["base"] = {{"type", "differential"}};
  EXPECT_EQ(LoadToy(dir, sidecar, "floating")->description().base.type, BaseType::kDifferential);
}

TEST(SrdfLoaderTest, ExplicitPostureValuesAndLinksNeedNoGroupStates) {
  const TempDir dir("explicit");
  nlohmann::json sidecar = ToySidecar();
  sidecar["end_effector"]["open"] = {{"f1", 0.03}};
  sidecar["end_effector"]["closed"] = {{"f1", 0.001}};
  sidecar["end_effector"]["links"] = {"hand", "finger1"};
  const auto m = LoadToy(dir, sidecar);
  EXPECT_THAT(m->open_hand(), ElementsAre(Pair(*m->FindQ("f1"), 0.03)));
  EXPECT_THAT(m->closed_hand(), ElementsAre(Pair(*m->FindQ("f1"), 0.001)));
  EXPECT_THAT(m->description().end_effector.links, ElementsAre("hand", "finger1"));
}

void ExpectToyError(const nlohmann::json& sidecar, const std::string& message) {
  const TempDir dir("errors");
  EXPECT_THAT([&] { LoadToy(dir, sidecar); }, ::testing::ThrowsMessage<InvalidArgument>(HasSubstr(message)));
}

TEST(SrdfLoaderTest, SidecarNamesNotInTheSrdfAreRefusedWithTheField) {
  nlohmann::json s = ToySidecar();
  s["arm"]["group"] = "arms";
  ExpectToyError(s, "SRDF 'toy.srdf': sidecar arm.group 'arms' is not a group of it (groups: 'arm', 'gripper', "
                    "'arm_joints', 'arm_links', 'two_chains')");
  s = ToySidecar();
  s["arm"]["group"] = "gripper";
  ExpectToyError(s, "line 4: <group name=\"gripper\"> is not a serial chain: link 'finger2' is not on the path from "
                    "the root to 'finger1'");
  s = ToySidecar();
  s["arm"]["group"] = "two_chains";
  ExpectToyError(s, "line 16: <group name=\"two_chains\"> has 2 <chain> elements: the arm is one serial chain");
  s = ToySidecar();
  s["end_effector"]["open"] = "opened";
  ExpectToyError(s, "sidecar end_effector.open 'opened' is not a group state of group 'gripper' (its states: "
                    "'open', 'shut', 'wide')");
  s = ToySidecar();
  s["end_effector"]["closed"] = "up";  // a state of the arm group
  ExpectToyError(s, "sidecar end_effector.closed 'up' is not a group state of group 'gripper'");
  s = ToySidecar();
  s["end_effector"]["srdf_end_effector"] = "tool";
  ExpectToyError(s, "sidecar end_effector.srdf_end_effector 'tool' is not an end-effector of it (end-effectors: 'ee')");
  s = ToySidecar();
  s["end_effector"]["open"] = "wide";
  ExpectToyError(s, "end_effector.open: mimic joint 'f2' = 0.01 disagrees with its source 'f1' = 0.04 (gives 0.04)");
  s = ToySidecar();
  s["end_effector"]["open"] = {{"f1", 0.5}};
  ExpectToyError(s, "end_effector.open: joint 'f1' = 0.5 is outside its limits [0, 0.04]");
  s = ToySidecar();
  s["end_effector"]["open"] = {{"j2", 0.1}};
  ExpectToyError(s, "end_effector.open: joint 'j2' moves the tool link 'l2' (a posture sets hand joints only)");
  s = ToySidecar();
  s["end_effector"]["closed"] = {{"grip", 0.0}};
  ExpectToyError(s, "end_effector.closed: joint 'grip' is not in the URDF");
  s = ToySidecar();
  s["end_effector"]["open"] = 3;
  ExpectToyError(s, "end_effector.open must be the name of an SRDF group state or an object");
  s = ToySidecar();
  s["arm"]["tip_link"] = "l2";
  ExpectToyError(s, "arm.group excludes base_link and tip_link");
  s = ToySidecar();
  s.erase("srdf");
  ExpectToyError(s, "arm.group names an SRDF element: the sidecar needs \"srdf\"");
}

TEST(SrdfLoaderTest, SrdfNamingLinksTheUrdfLacksIsRefused) {
  const TempDir dir("names");
  dir.Write("toy.urdf", ToyUrdf());
  dir.Write("toy.srdf", "<robot name='toy'>\n<group name='arm'><chain base_link='base' tip_link='l2'/></group>\n"
                        "<disable_collisions link1='base' link2='l3'/>\n</robot>\n");
  dir.Write("toy.json", R"({"urdf": "toy.urdf", "srdf": "toy.srdf", "arm": {"group": "arm"}})");
  EXPECT_THAT([&] { LoadRobot(dir.path() / "toy.json", PackageMap{dir.path(), {}, dir.path()}); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr(
                  "SRDF 'toy.srdf': line 3: <disable_collisions> attribute 'link2' names link 'l3', not in the URDF")));
  // A sidecar whose "srdf" leaves the models root is refused before it is read.
  dir.Write("toy.json", R"({"urdf": "toy.urdf", "srdf": "../../etc/passwd"})");
  EXPECT_THAT([&] { LoadRobot(dir.path() / "toy.json", PackageMap{dir.path(), {}, dir.path()}); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("resolves outside its root folder")));
}

TEST(SrdfLoaderTest, PandaFromUrdfSrdfAndAFewSidecarLines) {
  IMAP_REQUIRE_SHARED_DATA(data);
  const std::filesystem::path desc = data / "robots/example-robot-data/robots/panda_description";
  if (!std::filesystem::exists(desc / "srdf/panda_moveit.srdf")) GTEST_SKIP() << "panda_moveit.srdf absent";
  const TempDir dir("panda");
  nlohmann::json sidecar = nlohmann::json::parse(R"({
    "base": {"type": "fixed"}, "arm": {"group": "panda_arm"},
    "end_effector": {"type": "gripper3", "tip_radius": 0.01, "tip_spacing": 0.02, "opening": [0, 0.08],
                     "open": "open", "closed": "close"}})");
  sidecar["urdf"] = std::filesystem::relative(desc / "urdf/panda.urdf", dir.path()).string();
  sidecar["srdf"] = std::filesystem::relative(desc / "srdf/panda_moveit.srdf", dir.path()).string();
  dir.Write("panda.json", sidecar.dump());
  const PackageMap packages{data / "robots", {{"example-robot-data", data / "robots" / "example-robot-data"}}};
  const auto panda = LoadRobot(dir.path() / "panda.json", packages);
  const RobotDescription& d = panda->description();
  EXPECT_EQ(d.arm.base_link, "panda_link0");
  EXPECT_EQ(d.arm.tip_link, "panda_link8");
  EXPECT_EQ(panda->num_base_q(), 0);
  EXPECT_THAT(d.end_effector.links, ElementsAre("panda_hand", "panda_leftfinger", "panda_rightfinger"));
  const int finger = *panda->FindQ("panda_finger_joint1");
  EXPECT_THAT(panda->open_hand(), ElementsAre(Pair(finger, 0.035)));
  EXPECT_THAT(panda->closed_hand(), ElementsAre(Pair(finger, 0.0)));
  ASSERT_EQ(d.srdf_disabled_collisions.size(), 34u);
  EXPECT_THAT(d.srdf_disabled_collisions[21], Pair("panda_leftfinger", "panda_rightfinger"));
  // The passive finger joint mimics the other: it has no configuration entry to hold.
  EXPECT_THAT(d.passive_joints, ElementsAre("panda_finger_joint2"));
  EXPECT_TRUE(panda->passive_q().empty());
  // Without the sidecar's base the SRDF's floating virtual joint has no IMAP base to map to.
  sidecar.erase("base");
  dir.Write("panda.json", sidecar.dump());
  EXPECT_THAT([&] { LoadRobot(dir.path() / "panda.json", packages); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("<virtual_joint> 'virtual_joint' is floating")));
}

}  // namespace
}  // namespace imap::robot
