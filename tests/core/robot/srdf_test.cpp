#include "core/robot/srdf.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>
#include <map>

#include "core/common/check.h"
#include "robot_test_util.h"

namespace imap::robot {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;
using ::testing::Pair;

std::filesystem::path PandaSrdf(const std::filesystem::path& data) {
  return data / "robots/example-robot-data/robots/panda_description/srdf/panda_moveit.srdf";
}

TEST(SrdfTest, MoveItPandaGroupsChainsStatesAndPairsAreRead) {
  IMAP_REQUIRE_SHARED_DATA(data);
  if (!std::filesystem::exists(PandaSrdf(data))) GTEST_SKIP() << "panda_moveit.srdf not in ../shared/data";
  const Srdf s = LoadSrdf(PandaSrdf(data), "panda_moveit.srdf", {});
  EXPECT_EQ(s.robot_name, "panda");
  ASSERT_EQ(s.groups.size(), 3u);
  const SrdfGroup* arm = s.FindGroup("panda_arm");
  ASSERT_NE(arm, nullptr);
  ASSERT_EQ(arm->chains.size(), 1u);
  EXPECT_EQ(arm->chains[0].base_link, "panda_link0");
  EXPECT_EQ(arm->chains[0].tip_link, "panda_link8");
  EXPECT_EQ(arm->line, 4);
  const SrdfGroup* hand = s.FindGroup("hand");
  ASSERT_NE(hand, nullptr);
  EXPECT_THAT(hand->links, ElementsAre("panda_hand", "panda_leftfinger", "panda_rightfinger"));
  // <passive_joint> inside the group: the group's joint, and passive.
  EXPECT_THAT(hand->joints, ElementsAre("panda_finger_joint1", "panda_finger_joint2"));
  ASSERT_EQ(s.passive_joints.size(), 1u);
  EXPECT_EQ(s.passive_joints[0].name, "panda_finger_joint2");
  EXPECT_EQ(s.passive_joints[0].line, 59);
  EXPECT_THAT(s.FindGroup("panda_arm_hand")->subgroups, ElementsAre("panda_arm", "hand"));

  ASSERT_EQ(s.group_states.size(), 5u);
  const SrdfGroupState* ready = s.FindGroupState("panda_arm", "ready");
  ASSERT_NE(ready, nullptr);
  ASSERT_EQ(ready->values.size(), 7u);
  EXPECT_EQ(ready->values[3], std::make_pair(std::string("panda_joint4"), -2.356));
  EXPECT_EQ(ready->values[5], std::make_pair(std::string("panda_joint6"), 1.571));
  EXPECT_DOUBLE_EQ(s.FindGroupState("panda_arm", "transport")->values[1].second, -0.5599);
  EXPECT_THAT(s.FindGroupState("hand", "open")->values,
              ElementsAre(Pair("panda_finger_joint1", 0.035), Pair("panda_finger_joint2", 0.035)));
  EXPECT_THAT(s.FindGroupState("hand", "close")->values,
              ElementsAre(Pair("panda_finger_joint1", 0.0), Pair("panda_finger_joint2", 0.0)));
  EXPECT_EQ(s.FindGroupState("panda_arm", "open"), nullptr);  // states belong to their group

  ASSERT_EQ(s.end_effectors.size(), 1u);
  EXPECT_EQ(s.end_effectors[0].name, "hand");
  EXPECT_EQ(s.end_effectors[0].group, "hand");
  EXPECT_EQ(s.end_effectors[0].parent_link, "panda_link8");
  EXPECT_EQ(s.end_effectors[0].parent_group, "panda_arm");

  ASSERT_EQ(s.virtual_joints.size(), 1u);
  EXPECT_EQ(s.virtual_joints[0].type, VirtualJointType::kFloating);
  EXPECT_EQ(s.virtual_joints[0].parent_frame, "world");
  EXPECT_EQ(s.virtual_joints[0].child_link, "panda_link0");

  ASSERT_EQ(s.disabled_collisions.size(), 34u);
  EXPECT_EQ(s.disabled_collisions[0].link1, "panda_link0");
  EXPECT_EQ(s.disabled_collisions[0].link2, "panda_link1");
  EXPECT_EQ(s.disabled_collisions[0].reason, "Adjacent");
  EXPECT_EQ(s.disabled_collisions[21].link1, "panda_leftfinger");
  EXPECT_EQ(s.disabled_collisions[21].link2, "panda_rightfinger");
  EXPECT_EQ(s.disabled_collisions[21].reason, "Default");
  EXPECT_EQ(s.disabled_collisions.back().link1, "panda_link7");
  EXPECT_EQ(s.disabled_collisions.back().link2, "panda_rightfinger");
}

std::string Doc(const std::string& body) { return "<?xml version=\"1.0\"?>\n<robot name=\"r\">\n" + body + "</robot>\n"; }

void ExpectParseError(const std::string& xml, const std::string& message) {
  try {
    ParseSrdf(xml, "t.srdf");
    ADD_FAILURE() << "no error; expected: " << message;
  } catch (const std::exception& e) {
    EXPECT_THAT(e.what(), HasSubstr(message));
    EXPECT_THAT(e.what(), HasSubstr("SRDF 't.srdf'"));
  }
}

TEST(SrdfTest, MissingOrMalformedAttributesNameLineElementAndAttribute) {
  ExpectParseError(Doc("<group/>\n"), "line 3: <group> attribute 'name' is required");
  ExpectParseError(Doc("<group name=''/>\n"), "line 3: <group> attribute 'name' must not be empty");
  ExpectParseError(Doc("<group name='a'>\n<chain base_link='x'/>\n</group>\n"),
                   "line 4: <chain> attribute 'tip_link' is required");
  ExpectParseError(Doc("<group name='g'/>\n<group_state name='s' group='g'>\n<joint name='j' value='abc'/>\n"
                       "</group_state>\n"),
                   "line 5: <joint> attribute 'value' must be a finite number");
  ExpectParseError(Doc("<group name='g'/><group_state name='s' group='g'><joint name='j' value='inf'/></group_state>"),
                   "<joint> attribute 'value' must be a finite number");
  ExpectParseError(Doc("<group name='g'/><group_state name='s' group='g'><joint name='j' value='1 2'/></group_state>"),
                   "<joint> attribute 'value' must be one finite number");
  ExpectParseError(Doc("<group name='g'/><group_state name='s' group='g'><joint name='j'/></group_state>"),
                   "<joint> attribute 'value' is required");
  ExpectParseError(Doc("<group name='g'/><group_state name='s' group='g'><joint name='j' value='1'/>"
                       "<joint name='j' value='2'/></group_state>"),
                   "<joint> attribute 'name' repeats joint 'j' in group state 's'");
  ExpectParseError(Doc("<group name='g'/><group_state name='s' group='g'/>"), "<group_state> 's' has no <joint> value");
  ExpectParseError(Doc("<virtual_joint name='v' type='helical' parent_frame='w' child_link='b'/>"),
                   "<virtual_joint> attribute 'type' must be fixed, planar or floating; got 'helical'");
  ExpectParseError(Doc("<virtual_joint name='v' type='fixed' child_link='b'/>"),
                   "<virtual_joint> attribute 'parent_frame' is required");
  ExpectParseError(Doc("<disable_collisions link1='a'/>"), "<disable_collisions> attribute 'link2' is required");
  ExpectParseError(Doc("<disable_collisions link1='a' link2='a'/>"),
                   "<disable_collisions> attribute 'link2' names the same link as link1 ('a')");
  ExpectParseError(Doc("<end_effector name='e' group='g'/>"), "<end_effector> attribute 'parent_link' is required");
  ExpectParseError(Doc("<passive_joint/>"), "<passive_joint> attribute 'name' is required");
  ExpectParseError(Doc("<group name='a\tb'/>"), "<group> attribute 'name' must not contain control characters");
  ExpectParseError(Doc("<group name='" + std::string(kMaxSrdfNameLength + 1, 'x') + "'/>"),
                   "<group> attribute 'name' is longer than 256 bytes");
}

TEST(SrdfTest, UnknownAndRepeatedNamesInTheDocumentAreRefused) {
  ExpectParseError(Doc("<group name='g'/>\n<group name='g'/>\n"), "line 4: <group> attribute 'name' repeats group 'g'");
  ExpectParseError(Doc("<group_state name='s' group='nope'><joint name='j' value='0'/></group_state>"),
                   "<group_state> attribute 'group' names unknown group 'nope'");
  ExpectParseError(Doc("<group name='g'/><group_state name='s' group='g'><joint name='j' value='0'/></group_state>"
                       "<group_state name='s' group='g'><joint name='j' value='1'/></group_state>"),
                   "<group_state> attribute 'name' repeats state 's' of group 'g'");
  ExpectParseError(Doc("<end_effector name='e' parent_link='l' group='nope'/>"),
                   "<end_effector> attribute 'group' names unknown group 'nope'");
  ExpectParseError(Doc("<group name='g'/><end_effector name='e' parent_link='l' group='g' parent_group='arm'/>"),
                   "<end_effector> attribute 'parent_group' names unknown group 'arm'");
  ExpectParseError(Doc("<group name='g'/><end_effector name='e' parent_link='l' group='g'/>"
                       "<end_effector name='e' parent_link='l' group='g'/>"),
                   "<end_effector> attribute 'name' repeats end-effector 'e'");
  ExpectParseError(Doc("<virtual_joint name='v' type='fixed' parent_frame='w' child_link='b'/>"
                       "<virtual_joint name='v' type='fixed' parent_frame='w' child_link='b'/>"),
                   "<virtual_joint> attribute 'name' repeats virtual joint 'v'");
  ExpectParseError(Doc("<group name='a'>\n<group name='b'/>\n</group>\n"),
                   "line 3: <group name=\"a\"> includes unknown group 'b'");
  ExpectParseError(Doc("<group name='a'><group name='b'/></group>\n<group name='b'><group name='c'/></group>\n"
                       "<group name='c'><group name='a'/></group>\n"),
                   "includes group 'a', which includes it (a cycle of subgroups)");
}

TEST(SrdfTest, HostileTextIsRefusedBeforeTinyXmlReadsIt) {
  ExpectParseError(Doc("<group name='caf\xc3'/>"), "not UTF-8 text (malformed byte at offset 55)");
  ExpectParseError(Doc("<group name='\xed\xa0\x80'/>"), "not UTF-8 text");  // a surrogate
  ExpectParseError(std::string("<robot>\0</robot>", 16), "NUL byte at offset 7");
  ExpectParseError(Doc("<group name='a'>"), "not well-formed XML (row");
  ExpectParseError("<?xml version='1.0'?><robt/>", "no <robot> root element");
  ExpectParseError("", "not well-formed XML (row 0, column 0)");  // no document at all
  std::string deep;
  for (int i = 0; i < 40; ++i) deep += "<a>";
  for (int i = 0; i < 40; ++i) deep += "</a>";
  ExpectParseError(Doc(deep), "elements nested deeper than 32");
  std::string many;
  for (std::size_t i = 0; i <= kMaxSrdfElements; ++i) many += "<x/>";
  ExpectParseError(Doc(many), "more than 100000 elements");
  ExpectParseError(std::string(kMaxSrdfBytes + 1, ' '), "larger than 4194304 bytes");
  // Comments, CDATA and quoted '>' are not elements.
  std::string commented = "<!--";
  for (int i = 0; i < 40; ++i) commented += "<a>";
  commented += "-->";
  const Srdf s = ParseSrdf(Doc(commented + "<group name='a&gt;b'><link name='x/>'/></group>"), "t.srdf");
  ASSERT_EQ(s.groups.size(), 1u);
  EXPECT_EQ(s.groups[0].name, "a>b");
  EXPECT_THAT(s.groups[0].links, ElementsAre("x/>"));
}

TEST(SrdfTest, NamesNotInTheUrdfAreRefusedWithTheirElement) {
  const std::set<std::string> links = {"base", "l1", "hand"};
  const std::set<std::string> joints = {"j1", "f1"};
  auto expect = [&](const std::string& body, const std::string& message) {
    const Srdf s = ParseSrdf(Doc(body), "t.srdf");
    EXPECT_THAT([&] { CheckSrdfNames(s, links, joints, "base"); },
                ::testing::ThrowsMessage<InvalidArgument>(HasSubstr(message)));
  };
  expect("<group name='g'>\n<link name='hand'/>\n<link name='palm'/>\n</group>\n",
         "line 5: <link> attribute 'name' names link 'palm', not in the URDF");
  expect("<group name='g'><joint name='j9'/></group>", "<joint> attribute 'name' names joint 'j9', not in the URDF");
  expect("<group name='g'><chain base_link='base' tip_link='tip'/></group>",
         "<chain> attribute 'tip_link' names link 'tip', not in the URDF");
  expect("<group name='g'/><group_state name='s' group='g'><joint name='f2' value='0'/></group_state>",
         "<joint> attribute 'name' names joint 'f2', not in the URDF");
  expect("<group name='g'/><end_effector name='e' parent_link='l2' group='g'/>",
         "<end_effector> attribute 'parent_link' names link 'l2', not in the URDF");
  expect("<disable_collisions link1='base' link2='wheel'/>",
         "<disable_collisions> attribute 'link2' names link 'wheel', not in the URDF");
  expect("<passive_joint name='caster'/>", "<passive_joint> attribute 'name' names joint 'caster', not in the URDF");
  expect("<virtual_joint name='v' type='fixed' parent_frame='world' child_link='l1'/>",
         "<virtual_joint> attribute 'child_link' names 'l1', not the URDF's root link 'base'");
  const Srdf ok = ParseSrdf(Doc("<group name='g'><link name='hand'/><joint name='f1'/></group>"
                                "<virtual_joint name='v' type='planar' parent_frame='odom' child_link='base'/>"),
                            "t.srdf");
  EXPECT_NO_THROW(CheckSrdfNames(ok, links, joints, "base"));
  EXPECT_EQ(ok.virtual_joints[0].type, VirtualJointType::kPlanar);
}

TEST(SrdfTest, FilesOutsideTheConfineRootAreRefused) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / (std::string("imap-srdf-confine-") + std::to_string(::getpid()));
  std::filesystem::create_directories(dir / "root");
  std::ofstream(dir / "outside.srdf") << Doc("<group name='g'/>");
  std::ofstream(dir / "root" / "inside.srdf") << Doc("<group name='g'/>");
  EXPECT_EQ(LoadSrdf(dir / "root" / "inside.srdf", "inside.srdf", dir / "root").groups.size(), 1u);
  EXPECT_THAT([&] { LoadSrdf(dir / "root" / ".." / "outside.srdf", "../outside.srdf", dir / "root"); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("resolves outside its root folder")));
  EXPECT_THAT([&] { LoadSrdf(dir / "root" / "missing.srdf", "missing.srdf", dir / "root"); },
              ::testing::Throws<std::exception>());
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace imap::robot
