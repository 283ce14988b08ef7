// CheckMembers / ClosestName / EditDistance (protocol/params.h) and the range-checked getters.
#include <gtest/gtest.h>

#include <array>
#include <string>
#include <string_view>

#include "protocol/params.h"

namespace imap::protocol {
namespace {

using nlohmann::json;

std::string MessageOf(const json& obj, std::string_view field, std::initializer_list<std::string_view> known,
                      std::string_view owner = {}) {
  try {
    CheckMembers(obj, field, known, owner);
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

TEST(EditDistanceTest, CountsInsertionsDeletionsSubstitutionsAndTranspositions) {
  EXPECT_EQ(EditDistance("max_grasps", "max_grasps"), 0u);
  EXPECT_EQ(EditDistance("max_grasp", "max_grasps"), 1u);   // insertion
  EXPECT_EQ(EditDistance("max_graspss", "max_grasps"), 1u); // deletion
  EXPECT_EQ(EditDistance("max_grasbs", "max_grasps"), 1u);  // substitution
  EXPECT_EQ(EditDistance("max_garsps", "max_grasps"), 1u);  // adjacent transposition
  EXPECT_EQ(EditDistance("kitten", "sitting"), 3u);
  EXPECT_EQ(EditDistance("", "abc"), 3u);
  EXPECT_EQ(EditDistance("abc", ""), 3u);
  EXPECT_EQ(EditDistance("Friction", "friction"), 0u);  // ASCII case is ignored
}

TEST(ClosestNameTest, SuggestsTheNearestKnownNameWithinTheTypoBound) {
  const std::array<std::string_view, 4> known = {"max_grasps", "friction", "cone_edges", "seed"};
  EXPECT_EQ(ClosestName("max_grasp", known), "max_grasps");
  EXPECT_EQ(ClosestName("fricton", known), "friction");
  EXPECT_EQ(ClosestName("cone_egdes", known), "cone_edges");
  EXPECT_EQ(ClosestName("sede", known), "seed");
  // Three edits on a 10-letter name: a third of its length.
  EXPECT_EQ(ClosestName("maxx_grsp", known), "max_grasps");
  EXPECT_FALSE(ClosestName("object", known).has_value());
  EXPECT_FALSE(ClosestName("", known).has_value());
  // A one-letter name is never "close" to a two-letter one by replacing both.
  const std::array<std::string_view, 1> id = {"id"};
  EXPECT_FALSE(ClosestName("x", id).has_value());
  EXPECT_EQ(ClosestName("ic", id), "id");
}

TEST(ClosestNameTest, PrefersTheSmallestDistanceThenTheFirstListed) {
  const std::array<std::string_view, 3> known = {"tilt_angle", "tilt_steps", "roll_steps"};
  EXPECT_EQ(ClosestName("tilt_step", known), "tilt_steps");
  EXPECT_EQ(ClosestName("roll_step", known), "roll_steps");
  const std::array<std::string_view, 2> tie = {"abcd", "abce"};
  EXPECT_EQ(ClosestName("abcf", tie), "abcd");
}

TEST(ClosestNameTest, AHugeNameIsSkippedByItsLength) {
  const std::array<std::string_view, 1> known = {"object"};
  EXPECT_FALSE(ClosestName(std::string(1'000'000, 'o'), known).has_value());
}

TEST(CheckMembersTest, TopLevelTypoNamesTheFieldTheMethodAndTheKnownName) {
  EXPECT_EQ(MessageOf(json{{"object", 1}, {"max_grasp", 3}}, "params", {"object", "max_grasps"}, "GraspPlan"),
            "params.max_grasp is not a parameter of GraspPlan; did you mean max_grasps?");
}

TEST(CheckMembersTest, NestedTypoSaysMemberOfTheObject) {
  EXPECT_EQ(MessageOf(json{{"tilt_step", 2}}, "params.frames", {"tilt_steps", "tilt_angle"}),
            "params.frames.tilt_step is not a member of params.frames; did you mean tilt_steps?");
  // A shape's "params" object holds parameters.
  EXPECT_EQ(MessageOf(json{{"sid", 1}}, "params.object.params", {"side"}, "shape cube"),
            "params.object.params.sid is not a parameter of shape cube; did you mean side?");
}

TEST(CheckMembersTest, WithoutACloseNameTheKnownOnesAreListed) {
  EXPECT_EQ(MessageOf(json{{"colour", "red"}}, "params", {"object", "density"}, "Inspect"),
            "params.colour is not a parameter of Inspect (known: object, density)");
  EXPECT_EQ(MessageOf(json{{"verbose", true}}, "params", {}, "Status"),
            "params.verbose is not a parameter of Status (it takes none)");
}

TEST(CheckMembersTest, KnownMembersNullsAndNonObjectsPass) {
  EXPECT_EQ(MessageOf(json{{"object", 1}, {"density", nullptr}}, "params", {"object", "density"}, "Inspect"), "");
  EXPECT_EQ(MessageOf(json::object(), "params", {}, "Status"), "");
  EXPECT_EQ(MessageOf(json::array({1, 2}), "params", {"x"}), "");  // the caller checks the type
  // Keys match exactly: case matters for acceptance, not for the suggestion.
  EXPECT_EQ(MessageOf(json{{"Density", 1}}, "params", {"object", "density"}, "Inspect"),
            "params.Density is not a parameter of Inspect; did you mean density?");
}

TEST(CheckMembersTest, ALongMultibyteKeyIsCutOnACharacterBoundary) {
  std::string key = "a";
  for (int i = 0; i < 40; ++i) key += "\xC3\xA9";  // then 80 bytes of U+00E9: byte 64 is mid-character
  const std::string msg = MessageOf(json{{key, 1}}, "params", {"object"}, "Inspect");
  ASSERT_FALSE(msg.empty());
  // "a" and 31 whole characters (63 bytes) then "...": the message is valid UTF-8.
  EXPECT_EQ(msg.substr(0, 7 + 63 + 3), "params." + key.substr(0, 63) + "...");
  EXPECT_NO_THROW((void)json(msg).dump());
}

TEST(RangeGettersTest, NumbersOutsideTheirRangeNameTheFieldAndTheRange) {
  const json p = {{"friction", 20.0}, {"scale", -1.0}, {"x", "1"}, {"ok", 0.5}};
  try {
    (void)GetPositiveNumberAtMostOr(p, "params", "friction", 10.0, 0.5);
    FAIL() << "no throw";
  } catch (const ParamError& e) {
    EXPECT_STREQ(e.what(), "params.friction must be a number in (0, 10], got 20.0");
  }
  try {
    (void)GetNumberInOr(p, "params.object", "scale", 1e-6, 1e6, 1.0);
    FAIL() << "no throw";
  } catch (const ParamError& e) {
    EXPECT_STREQ(e.what(), "params.object.scale must be a number in [1e-06, 1e+06], got -1.0");
  }
  EXPECT_THROW((void)GetNumberInOr(p, "params", "x", 0.0, 1.0, 0.0), ParamError);
  EXPECT_DOUBLE_EQ(GetNumberInOr(p, "params", "ok", 0.0, 1.0, 0.0), 0.5);
  EXPECT_DOUBLE_EQ(GetNumberInOr(p, "params", "absent", 0.0, 1.0, 0.25), 0.25);
  EXPECT_DOUBLE_EQ(GetPositiveNumberAtMostOr(p, "params", "ok", 0.5, 1.0), 0.5);  // the bound is inclusive
}

}  // namespace
}  // namespace imap::protocol
