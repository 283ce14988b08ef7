// Strict wire types (protocol/wire_types.h): unknown members refused with a suggestion, and the
// working range of poses, points, scales and configurations.
#include <gtest/gtest.h>

#include <string>

#include "protocol/params.h"
#include "protocol/wire_types.h"

namespace imap::protocol {
namespace {

using nlohmann::json;

template <class F>
std::string MessageOf(F&& f) {
  try {
    f();
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

TEST(StrictWireTypesTest, PoseRefusesUnknownMembersAndOutOfRangePositions) {
  EXPECT_EQ(MessageOf([] { ParsePose(json::parse(R"({"xyz":[0,0,1]})"), "params.object.pose"); }),
            "params.object.pose.xyz is not a member of params.object.pose (known: position, orientation)");
  EXPECT_EQ(MessageOf([] { ParsePose(json::parse(R"({"positon":[0,0,1]})"), "params.object.pose"); }),
            "params.object.pose.positon is not a member of params.object.pose; did you mean position?");
  EXPECT_EQ(
      MessageOf([] { ParsePose(json::parse(R"({"orientation":{"x":0,"y":0,"z":0,"w":1,"v":0}})"), "p.pose"); }),
      "p.pose.orientation.v is not a member of p.pose.orientation (known: x, y, z, w)");
  EXPECT_NE(MessageOf([] { ParsePose(json::parse(R"({"position":[1e300,0,0]})"), "params.object.pose"); })
                .find("params.object.pose.position must be [x, y, z] with |x|, |y|, |z| <= 10000"),
            std::string::npos);
  EXPECT_NE(MessageOf([] { ParsePose(json::parse(R"({"position":[0,-10000.5,0]})"), "p"); }), "");
  EXPECT_EQ(MessageOf([] { ParsePose(json::parse(R"({"position":[0,-10000,0]})"), "p"); }), "");  // inclusive
}

TEST(StrictWireTypesTest, ObjectSpecRefusesMembersOfAnotherKind) {
  EXPECT_EQ(MessageOf([] { ParseObjectSpec(json::parse(R"({"shape":"box","scael":2})"), "params.object"); }),
            "params.object.scael is not a member of params.object; did you mean scale?");
  // "format" belongs to data, "params" to shape.
  EXPECT_NE(MessageOf([] { ParseObjectSpec(json::parse(R"({"shape":"box","format":"stl"})"), "params.object"); })
                .find("params.object.format is not a member of params.object"),
            std::string::npos);
  EXPECT_NE(MessageOf([] { ParseObjectSpec(json::parse(R"({"file":"a.stl","params":{}})"), "params.object"); })
                .find("params.object.params is not a member of params.object"),
            std::string::npos);
  // A misspelt kind is named before the "exactly one" count.
  EXPECT_EQ(MessageOf([] { ParseObjectSpec(json::parse(R"({"shap":"box"})"), "params.object"); }),
            "params.object.shap is not a member of params.object; did you mean shape?");
  EXPECT_EQ(MessageOf([] {
              ParseObjectSpec(json::parse(R"({"mesh":{"vertices":[],"triangles":[],"normals":[]}})"), "o");
            }),
            "o.mesh.normals is not a member of o.mesh (known: vertices, triangles)");
}

TEST(StrictWireTypesTest, ScaleIsWithinTheWorkingRange) {
  EXPECT_NE(MessageOf([] { ParseObjectSpec(json::parse(R"({"shape":"box","scale":1.8e19})"), "params.object"); })
                .find("params.object.scale must be a number in [1e-06, 1e+06]"),
            std::string::npos);
  EXPECT_NE(MessageOf([] { ParseObjectSpec(json::parse(R"({"shape":"box","scale":1e-7})"), "params.object"); }), "");
  EXPECT_NE(MessageOf([] { ParseObjectSpec(json::parse(R"({"shape":"box","scale":"2"})"), "params.object"); }), "");
  EXPECT_DOUBLE_EQ(ParseObjectSpec(json::parse(R"({"shape":"box","scale":1e6})"), "o").scale, kMaxScale);
  EXPECT_DOUBLE_EQ(ParseObjectSpec(json::parse(R"({"shape":"box","scale":1e-6})"), "o").scale, kMinScale);
}

TEST(StrictWireTypesTest, ConfigurationValuesAreBounded) {
  EXPECT_NE(MessageOf([] { ParseConfiguration(json::parse(R"({"base_x":1e300})"), "params.goal"); })
                .find("params.goal.base_x must be a number in [-10000, 10000]"),
            std::string::npos);
  EXPECT_NE(MessageOf([] { ParseConfiguration(json::parse(R"({"base_x":true})"), "params.goal"); }), "");
  EXPECT_DOUBLE_EQ(ParseConfiguration(json::parse(R"({"base_x":-3.5})"), "g").at("base_x"), -3.5);
}

TEST(StrictWireTypesTest, PointsAreBoundedButVectorsAreNot) {
  EXPECT_NE(MessageOf([] { ParsePoint(json::parse("[0, 2e4, 0]"), "params.a"); }), "");
  EXPECT_EQ(ParsePoint(json::parse("[0, 1e4, -1e4]"), "params.a")[2], -1e4);
  EXPECT_EQ(ParseVec3(json::parse("[0, 2e4, 0]"), "params.a")[1], 2e4);
}

}  // namespace
}  // namespace imap::protocol
