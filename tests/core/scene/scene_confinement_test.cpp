// Every file a scene names is confined to the models root (issue 17, defect 2): meshes, robot
// sidecars, their URDFs and the meshes those reference, whatever the spelling (absolute, "..",
// package://, file://, a symlink), and only regular files are opened.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/common/check.h"
#include "core/common/confined_file.h"
#include "core/scene/scene_file.h"
#include "scene_test_util.h"

namespace imap::scene {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::Not;

constexpr const char* kSecret = "SECRET_7f3a9c";

/// An ASCII STL tetrahedron (unit legs).
std::string TetraStl() {
  std::string s = "solid t\n";
  const char* faces[4][3] = {{"0 0 0", "0 1 0", "1 0 0"}, {"0 0 0", "1 0 0", "0 0 1"},
                             {"0 0 0", "0 0 1", "0 1 0"}, {"1 0 0", "0 1 0", "0 0 1"}};
  for (const auto& f : faces) {
    s += "facet normal 0 0 0\nouter loop\n";
    for (const char* v : f) s += std::string("vertex ") + v + "\n";
    s += "endloop\nendfacet\n";
  }
  return s + "endsolid t\n";
}

void Write(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file, std::ios::binary) << text;
}

/// A models root with a one-link mesh robot, a mesh, and a secret outside it:
///   <base>/models/{objects/tetra.stl, meshes/link.stl, robots/<name>.json|.urdf}
///   <base>/outside/{secret.stl, secret.json, secret.urdf}
class SceneConfinementTest : public ::testing::Test {
 protected:
  void SetUp() override {
    base_ = fs::temp_directory_path() /
            ("imap-confine-" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(base_);
    root_ = base_ / "models";
    outside_ = base_ / "outside";
    Write(root_ / "objects" / "tetra.stl", TetraStl());
    Write(root_ / "meshes" / "link.stl", TetraStl());
    Write(outside_ / "secret.stl", TetraStl());
    Write(outside_ / "secret.json", std::string(R"({"name": "s", "urdf": ")") + kSecret + "\x01");
    Write(outside_ / "secret.urdf", Urdf("meshes/link.stl"));
  }
  void TearDown() override { fs::remove_all(base_); }

  static std::string Urdf(const std::string& mesh) {
    return "<?xml version='1.0'?><robot name='r'><link name='base'><collision><geometry><mesh filename='" + mesh +
           "'/></geometry></collision></link></robot>";
  }
  /// robots/<name>.json naming robots/<name>.urdf, whose one link uses `mesh`.
  void AddRobot(const std::string& name, const std::string& mesh, const std::string& urdf_field = "") {
    Write(root_ / "robots" / (name + ".json"),
          nlohmann::json{{"name", name}, {"urdf", urdf_field.empty() ? name + ".urdf" : urdf_field}}.dump());
    Write(root_ / "robots" / (name + ".urdf"), Urdf(mesh));
  }
  std::shared_ptr<const SceneModel> Load(const std::string& text) const {
    return LoadSceneFromJson(nlohmann::json::parse(text), "inline.json", root_, testing::TestOptions(200));
  }
  std::string Object(const std::string& mesh) const {
    return R"({"objects": [{"name": "o", "mesh": ")" + mesh + R"("}]})";
  }
  std::string Robot(const std::string& model) const {
    return R"({"robots": [{"name": "r", "model": ")" + model + R"("}]})";
  }

  fs::path base_, root_, outside_;
};

TEST_F(SceneConfinementTest, MeshInsideTheRootLoads) {
  const auto scene = Load(Object("objects/tetra.stl"));
  EXPECT_EQ(scene->objects()[0].mesh->num_triangles(), 4);
}

TEST_F(SceneConfinementTest, MeshOutsideTheRootIsRefusedBeforeItIsRead) {
  for (const std::string& mesh : {(outside_ / "secret.stl").string(), std::string("../outside/secret.stl"),
                                  std::string("objects/../../outside/secret.stl")}) {
    EXPECT_THAT([&] { Load(Object(mesh)); },
                ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("inline.json: objects[0].mesh")))
        << mesh;
  }
  // A link inside the root pointing outside is followed and refused.
  fs::create_symlink(outside_ / "secret.stl", root_ / "objects" / "link.stl");
  EXPECT_THAT([&] { Load(Object("objects/link.stl")); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("resolves outside its root folder")));
}

TEST_F(SceneConfinementTest, SpecialFilesAreRefusedWithoutBlocking) {
  ASSERT_EQ(::mkfifo((root_ / "objects" / "fifo.stl").c_str(), 0600), 0);
  EXPECT_THAT([&] { Load(Object("objects/fifo.stl")); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("must name a regular file")));
  fs::create_directories(root_ / "robots");
  ASSERT_EQ(::mkfifo((root_ / "robots" / "fifo.json").c_str(), 0600), 0);
  EXPECT_THAT([&] { Load(Robot("robots/fifo.json")); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("must name a regular file")));
  EXPECT_THAT([&] { Load(Object("objects")); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("must name a regular file")));
}

TEST_F(SceneConfinementTest, RobotSidecarOutsideTheRootIsRefusedAndNothingIsQuoted) {
  for (const std::string& model : {std::string("/etc/passwd"), std::string("/proc/self/environ"),
                                   std::string("../../../../../../etc/passwd"), std::string("../outside/secret.json")}) {
    try {
      Load(Robot(model));
      ADD_FAILURE() << model << " was loaded";
    } catch (const InvalidArgument& e) {
      EXPECT_THAT(e.what(), HasSubstr("inline.json: robots[0].model")) << model;
      EXPECT_THAT(e.what(), Not(HasSubstr("root:"))) << model;
      EXPECT_THAT(e.what(), Not(HasSubstr(kSecret))) << model;
    } catch (const std::exception& e) {
      ADD_FAILURE() << model << ": " << e.what();
    }
  }
  fs::create_directories(root_ / "robots");
  fs::create_symlink("/etc/passwd", root_ / "robots" / "passwd.json");
  EXPECT_THAT([&] { Load(Robot("robots/passwd.json")); },
              ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("resolves outside its root folder")));
}

TEST_F(SceneConfinementTest, MalformedSidecarErrorNamesThePositionNotTheContent) {
  fs::create_directories(root_ / "robots");
  fs::copy_file(outside_ / "secret.json", root_ / "robots" / "bad.json");
  try {
    Load(Robot("robots/bad.json"));
    FAIL() << "loaded";
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("malformed JSON at byte"));
    EXPECT_THAT(e.what(), Not(HasSubstr(kSecret)));
  }
}

TEST_F(SceneConfinementTest, UrdfAndItsMeshesStayInsideTheRoot) {
  // Inside: package://, and ".." that stays inside the root.
  AddRobot("pkg", "package://meshes/link.stl");
  AddRobot("rel", "../meshes/link.stl");
  EXPECT_EQ(Load(Robot("robots/pkg.json"))->robots()[0].model().links()[0].collisions.size(), 1u);
  EXPECT_EQ(Load(Robot("robots/rel.json"))->robots()[0].model().links()[0].collisions.size(), 1u);
  // Outside: absolute, file://, "..", package:// climbing out.
  const std::string secret = (outside_ / "secret.stl").string();
  AddRobot("abs", secret);
  AddRobot("uri", "file://" + secret);
  AddRobot("up", "../../outside/secret.stl");
  AddRobot("pkgup", "package://meshes/../../outside/secret.stl");
  for (const char* name : {"abs", "uri", "up", "pkgup"}) {
    EXPECT_THAT([&] { Load(Robot(std::string("robots/") + name + ".json")); },
                ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("link 'base': mesh")))
        << name;
  }
  // The sidecar's "urdf" is confined too.
  AddRobot("side_abs", "package://meshes/link.stl", (outside_ / "secret.urdf").string());
  AddRobot("side_up", "package://meshes/link.stl", "../../outside/secret.urdf");
  for (const char* name : {"side_abs", "side_up"}) {
    EXPECT_THAT([&] { Load(Robot(std::string("robots/") + name + ".json")); },
                ::testing::ThrowsMessage<InvalidArgument>(HasSubstr("resolves outside its root folder")))
        << name;
  }
}

}  // namespace
}  // namespace imap::scene
