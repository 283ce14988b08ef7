#include "server/handlers/shape_factory.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>

#include "protocol/params.h"

namespace imap::server {
namespace {

using ::testing::HasSubstr;
using nlohmann::json;

/// Expects MakeShape to refuse `params` of `shape` with a ParamError naming `field`.
void ExpectRefused(const std::string& shape, const json& params, const std::string& field) {
  const auto start = std::chrono::steady_clock::now();
  try {
    MakeShape(shape, params, "params.object");
    ADD_FAILURE() << shape << " " << params.dump() << " was built";
  } catch (const protocol::ParamError& e) {
    EXPECT_THAT(e.what(), HasSubstr(field));
    EXPECT_THAT(e.what(), HasSubstr("more than the limit of 2000000"));
  }
  // Refused from its params, before a triangle is built.
  EXPECT_LT(std::chrono::steady_clock::now() - start, std::chrono::milliseconds(100));
}

TEST(ShapeFactoryTest, ShapesOverTheTriangleCapAreRefusedBeforeBuilding) {
  ExpectRefused("torus", {{"major_segments", 2048}, {"minor_segments", 2048}}, "params.object.params.major_segments");
  ExpectRefused("banana", {{"segments", 2048}, {"rings", 2048}}, "params.object.params.rings");
}

TEST(ShapeFactoryTest, ShapesAtTheCapAreBuilt) {
  const geometry::Mesh torus = MakeShape("torus", {{"major_segments", 1000}, {"minor_segments", 1000}}, "params.object");
  EXPECT_EQ(torus.num_triangles(), 2'000'000);
  EXPECT_GT(MakeShape("banana", {{"segments", 64}, {"rings", 64}}, "params.object").num_triangles(), 0);
}

}  // namespace
}  // namespace imap::server
