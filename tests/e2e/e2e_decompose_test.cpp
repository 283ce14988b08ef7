// Decompose and GraspPlan's decomposition end to end: the parts re-checked here as meshes.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "clients/client.h"
#include "core/geometry/mass_properties.h"
#include "core/geometry/mesh_io.h"
#include "core/geometry/shapes.h"
#include "core/geometry/validation.h"
#include "protocol/base64.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_fixture.h"

namespace imap {
namespace {

namespace pc = imap::protocol;
using Json = nlohmann::json;

using e2e::ErrorCode;

class DecomposeE2eTest : public e2e::ImapdSuite<DecomposeE2eTest> {
 protected:
  static void SetUpTestSuite() { StartImapd({"--workers", "2"}); }
};

geometry::Mesh MeshFromJson(const Json& j) {
  geometry::Mesh m;
  for (const Json& v : j["vertices"]) m.vertices.emplace_back(v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
  for (const Json& t : j["triangles"]) m.triangles.emplace_back(t[0].get<int>(), t[1].get<int>(), t[2].get<int>());
  return m;
}

TEST_F(DecomposeE2eTest, MugPartsAreSolidsWhoseVolumesAddUpInTheWorldFrame) {
  Client c = Connect();
  const Json r = c.call("Decompose", Json::parse(R"({"object":{"shape":"mug","pose":{"position":[1,2,0.5]}}})"));
  EXPECT_EQ(r["method"], "acd");
  ASSERT_GE(r["parts"].size(), 2u);
  const double whole = geometry::CalcSignedVolume(geometry::MakeMug());
  double sum = 0.0;
  for (const Json& p : r["parts"]) {
    const geometry::Mesh m = MeshFromJson(p["mesh"]);
    EXPECT_TRUE(geometry::ValidateMesh(m).IsSolid());
    const double v = geometry::CalcSignedVolume(m);
    EXPECT_NEAR(v, p["volume"].get<double>(), 1e-12);
    EXPECT_LE(p["concavity"].get<double>(), r["stats"]["lambda"].get<double>() + 1e-12);
    // Posed: the mug stands at (1, 2, 0.5).
    EXPECT_GT(m.CalcBoundingBox().min.z(), 0.5 - 1e-9);
    sum += v;
  }
  EXPECT_NEAR(sum, whole, 1e-9 * whole);
  EXPECT_EQ(r["tree"][0]["parent"], -1);
}

TEST_F(DecomposeE2eTest, IadOnABottleGivesSixPartsAndExportsReadBack) {
  Client c = Connect();
  const Json r = c.call("Decompose", Json::parse(R"({"object":{"shape":"bottle"},"method":"iad","output":"summary",
      "export":{"format":"stl"}})"));
  ASSERT_EQ(r["parts"].size(), 6u);
  EXPECT_EQ(r["partitions"], 3);
  EXPECT_FALSE(r["parts"][0].contains("mesh"));
  ASSERT_EQ(r["files"].size(), 6u);
  for (const Json& f : r["files"]) {
    const auto bytes = pc::DecodeBase64(f["base64"].get<std::string>());
    ASSERT_TRUE(bytes.has_value());
    const geometry::Mesh m = geometry::LoadMeshFromMemory(bytes->data(), bytes->size(), "stl");
    const int part = f["part"].get<int>();
    EXPECT_NEAR(geometry::CalcSignedVolume(m), r["parts"][part]["volume"].get<double>(),
                1e-5 * r["parts"][part]["volume"].get<double>());  // STL stores floats
  }
}

TEST_F(DecomposeE2eTest, OneGlbHoldsEveryPart) {
  Client c = Connect();
  const Json r = c.call("Decompose", Json::parse(R"({"object":{"shape":"mug"},"output":"summary",
      "export":{"format":"glb","single_file":true}})"));
  ASSERT_EQ(r["files"].size(), 1u);
  const auto bytes = pc::DecodeBase64(r["files"][0]["base64"].get<std::string>());
  ASSERT_TRUE(bytes.has_value());
  const geometry::Mesh all = geometry::LoadMeshFromMemory(bytes->data(), bytes->size(), "glb");
  int triangles = 0;
  for (const Json& p : r["parts"]) triangles += p["triangles"].get<int>();
  EXPECT_EQ(all.num_triangles(), triangles);
  EXPECT_NEAR(geometry::CalcSignedVolume(all), geometry::CalcSignedVolume(geometry::MakeMug()), 1e-6 * 3e-4);
}

TEST_F(DecomposeE2eTest, BadRequestsAreRefusedClearly) {
  Client c = Connect();
  std::string msg;
  EXPECT_EQ(ErrorCode(c, "Decompose", Json::parse(R"({"object":{"shape":"mug"},"method":"voronoi"})"), &msg),
            pc::kInvalidParams);
  EXPECT_NE(msg.find("method"), std::string::npos) << msg;
  EXPECT_EQ(ErrorCode(c, "Decompose", Json::parse(R"({"object":{"shape":"mug"},"lambda":-1})"), &msg), pc::kInvalidParams);
  EXPECT_NE(msg.find("lambda"), std::string::npos) << msg;
  // The exact method refuses big meshes before running for minutes.
  EXPECT_EQ(ErrorCode(c, "Decompose", Json::parse(R"({"object":{"shape":"mug"},"method":"exact","max_triangles":100})"), &msg),
            pc::kInvalidParams);
  EXPECT_NE(msg.find("100"), std::string::npos) << msg;
  EXPECT_EQ(ErrorCode(c, "Decompose", Json::parse(R"({"object":{"shape":"mug"},"export":{"format":"docx"}})"), &msg),
            pc::kInvalidParams);
  // The server still answers.
  EXPECT_NO_THROW(c.call("Status", Json::object()));
}

TEST_F(DecomposeE2eTest, GraspPlanWithDecompositionGraspsABottleByItsNeck) {
  Client c = Connect();
  const Json params = Json::parse(R"({"object":{"shape":"bottle"},"max_grasps":1,
      "hand":{"max_opening":0.05,"finger_length":0.06,"tip_radius":0.008,"tip_spacing":0.02},
      "frames":{"displacement_steps":0}})");
  std::string msg;
  EXPECT_EQ(ErrorCode(c, "GraspPlan", params, &msg), pc::kPlanningFailed) << msg;
  Json with = params;
  with["decomposition"] = Json::parse(R"({"lambda":0.01})");
  const Json r = c.call("GraspPlan", with);
  ASSERT_EQ(r["grasps"].size(), 1u);
  EXPECT_GT(r["grasps"][0]["component"].get<int>(), 0);
  for (const Json& ct : r["grasps"][0]["contacts"]) EXPECT_GT(ct["point"][2].get<double>(), 0.6 * 0.25);
  EXPECT_GE(r["stats"]["components_tried"].size(), 1u);
  EXPECT_EQ(r["decomposition"]["strategy"], "iterative");
}

}  // namespace
}  // namespace imap
