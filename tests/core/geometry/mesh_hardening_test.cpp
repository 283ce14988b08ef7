// Mesh loading under hostile input: references outside the data or the root, special files,
// size and count limits, instancing, the stop token, the malformed reproducers in
// ../shared/data/malformed and every truncation of small valid files.
#include <fcntl.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <future>
#include <iterator>
#include <string>
#include <vector>

#include "core/common/check.h"
#include "core/common/stop_token.h"
#include "core/geometry/mesh_io.h"
#include "core/geometry/validation.h"
#include "test_support.h"

namespace imap::geometry {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

template <typename T>
void Append(std::string& s, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  s.append(b, sizeof(T));
}

/// 36 bytes of positions (0,0,0) (1,0,0) (0,1,0) then 8 bytes of uint16 indices 0 1 2 (padded).
std::string TriangleBin() {
  std::string bin;
  for (const float v : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f}) Append(bin, v);
  for (const std::uint16_t i : {0, 1, 2, 0}) Append(bin, i);
  return bin;
}

/// glTF JSON of one triangle (TriangleBin in buffer 0, described by `buffer`) instanced by
/// `nodes` (a JSON array) under scene roots `roots`; `extra` is appended to the top object.
std::string TriangleGltf(const std::string& buffer, const std::string& nodes = R"([{"mesh":0}])",
                         const std::string& roots = "[0]", const std::string& extra = "") {
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":)" + roots + R"(}],"nodes":)" + nodes +
         R"(,"meshes":[{"primitives":[{"attributes":{"POSITION":0},"indices":1}]}],)"
         R"("buffers":[)" + buffer + R"(],)"
         R"("bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":6}],)"
         R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"},)"
         R"({"bufferView":1,"componentType":5123,"count":3,"type":"SCALAR"}])" + extra + "}";
}

/// A GLB container of `json` and, when not empty, a BIN chunk `bin`.
std::string Glb(std::string json, std::string bin) {
  while (json.size() % 4 != 0) json.push_back(' ');
  while (bin.size() % 4 != 0) bin.push_back('\0');
  std::string out;
  Append(out, std::uint32_t{0x46546C67});
  Append(out, std::uint32_t{2});
  Append(out, static_cast<std::uint32_t>(12 + 8 + json.size() + (bin.empty() ? 0 : 8 + bin.size())));
  Append(out, static_cast<std::uint32_t>(json.size()));
  Append(out, std::uint32_t{0x4E4F534A});
  out += json;
  if (!bin.empty()) {
    Append(out, static_cast<std::uint32_t>(bin.size()));
    Append(out, std::uint32_t{0x004E4942});
    out += bin;
  }
  return out;
}

std::string UriBuffer(const std::string& uri) { return R"({"byteLength":44,"uri":")" + uri + R"("})"; }

/// Peak resident set size of this process [bytes].
long long PeakRss() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<long long>(u.ru_maxrss) * 1024;
}

/// Expects `load` to throw IoError whose message has `part`.
void ExpectIoError(const std::function<void()>& load, const std::string& part) {
  try {
    load();
    ADD_FAILURE() << "no IoError (expected one with \"" << part << "\")";
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr(part));
  }
}

/// Expects loading `bytes` as `format` from memory to throw IoError naming "<memory>.format"
/// or to return a non-empty mesh with finite vertices and indices in range.
void ExpectCleanResult(const std::string& bytes, const std::string& format, const MeshLoadOptions& options = {}) {
  try {
    const Mesh m = LoadMeshFromMemory(bytes.data(), bytes.size(), format, options);
    const MeshReport r = ValidateMesh(m);
    EXPECT_EQ(r.invalid_faces, 0);
    EXPECT_EQ(r.non_finite_vertices, 0);
    EXPECT_GT(m.num_triangles(), 0);
  } catch (const IoError& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot load '<memory>." + format + "'"));
  }
}

class MeshHardeningTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / (std::string("imap_mesh_hard_") + info->name() + "_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "root");
  }
  void TearDown() override { fs::remove_all(dir_); }

  fs::path Write(const fs::path& rel, const std::string& bytes) const {
    const fs::path p = dir_ / rel;
    fs::create_directories(p.parent_path());
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  fs::path Fifo(const fs::path& rel) const {
    const fs::path p = dir_ / rel;
    fs::create_directories(p.parent_path());
    EXPECT_EQ(::mkfifo(p.c_str(), 0600), 0) << std::strerror(errno);
    return p;
  }

  /// Runs `load` on another thread and expects it to finish within 10 s; a load blocked on
  /// `fifo` is released by opening and closing its write end, so the test fails, not hangs.
  static void ExpectPrompt(const fs::path& fifo, const std::function<void()>& load) {
    auto done = std::async(std::launch::async, load);
    if (done.wait_for(std::chrono::seconds(10)) != std::future_status::ready) {
      ADD_FAILURE() << "the load blocked on " << fifo;
      const int fd = ::open(fifo.c_str(), O_WRONLY | O_NONBLOCK);
      if (fd >= 0) ::close(fd);
    }
    done.get();
  }

  fs::path dir_;
};

// ---- defect 1: no reference leaves the data, or the root ---------------------------------

TEST_F(MeshHardeningTest, InlineGlbWithExternalBufferUriIsRefused) {
  const std::string bin = TriangleBin();
  Write("root/tri.bin", bin);
  for (const std::string uri : {"/etc/passwd", "../../../../etc/passwd", "file:///etc/passwd", "tri.bin",
                                "http://example.com/x.bin", "%2Fetc%2Fpasswd"}) {
    SCOPED_TRACE(uri);
    const std::string glb = Glb(TriangleGltf(UriBuffer(uri)), "");
    ExpectIoError([&] { LoadMeshFromMemory(glb.data(), glb.size(), "glb"); }, "references data outside the mesh");
    const std::string gltf = TriangleGltf(UriBuffer(uri));
    ExpectIoError([&] { LoadMeshFromMemory(gltf.data(), gltf.size(), "gltf"); }, "references data outside the mesh");
  }
}

TEST_F(MeshHardeningTest, InlineGltfWithExternalImageUriIsRefused) {
  const std::string b64 = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA=";
  const std::string gltf = TriangleGltf(R"({"byteLength":44,"uri":"data:application/octet-stream;base64,)" + b64 + R"("})",
                                        R"([{"mesh":0}])", "[0]", R"(,"images":[{"uri":"/etc/passwd"}])");
  ExpectIoError([&] { LoadMeshFromMemory(gltf.data(), gltf.size(), "gltf"); }, "image 0 uri '/etc/passwd'");
}

TEST_F(MeshHardeningTest, FileGltfReadsBuffersInsideTheRootOnly) {
  Write("root/sub/tri.bin", TriangleBin());
  const fs::path ok = Write("root/a/tri.gltf", TriangleGltf(UriBuffer("../sub/tri.bin")));
  MeshLoadOptions in_root;
  in_root.confine_root = dir_ / "root";
  EXPECT_EQ(LoadMesh(ok, in_root).num_triangles(), 1);
  // The default root is the mesh file's own directory.
  ExpectIoError([&] { LoadMesh(ok); }, "resolves outside its root folder");

  Write("secret.bin", TriangleBin());
  const fs::path out = Write("root/out.gltf", TriangleGltf(UriBuffer("../secret.bin")));
  ExpectIoError([&] { LoadMesh(out, in_root); }, "buffer 0 uri: \"../secret.bin\" resolves outside its root folder");
  const fs::path abs = Write("root/abs.gltf", TriangleGltf(UriBuffer((dir_ / "root/sub/tri.bin").string())));
  ExpectIoError([&] { LoadMesh(abs, in_root); }, "is an absolute path");
  const fs::path scheme = Write("root/scheme.gltf", TriangleGltf(UriBuffer("file:///etc/passwd")));
  ExpectIoError([&] { LoadMesh(scheme, in_root); }, "names a uri scheme");
  fs::create_symlink(dir_ / "secret.bin", dir_ / "root/link.bin");
  const fs::path link = Write("root/link.gltf", TriangleGltf(UriBuffer("link.bin")));
  ExpectIoError([&] { LoadMesh(link, in_root); }, "resolves outside its root folder");
  const fs::path missing = Write("root/missing.gltf", TriangleGltf(UriBuffer("nope.bin")));
  ExpectIoError([&] { LoadMesh(missing, in_root); }, "buffer 0 uri");
}

TEST_F(MeshHardeningTest, FileGltfImageOutsideTheRootIsRefusedAndAMissingOneIgnored) {
  Write("root/tri.bin", TriangleBin());
  Write("secret.png", "not an image");
  MeshLoadOptions in_root;
  in_root.confine_root = dir_ / "root";
  const fs::path out =
      Write("root/img_out.gltf", TriangleGltf(UriBuffer("tri.bin"), R"([{"mesh":0}])", "[0]", R"(,"images":[{"uri":"../secret.png"}])"));
  ExpectIoError([&] { LoadMesh(out, in_root); }, "image 0 uri: \"../secret.png\" resolves outside its root folder");
  const fs::path missing =
      Write("root/img_missing.gltf", TriangleGltf(UriBuffer("tri.bin"), R"([{"mesh":0}])", "[0]", R"(,"images":[{"uri":"tex.png"}])"));
  EXPECT_EQ(LoadMesh(missing, in_root).num_triangles(), 1);
}

TEST_F(MeshHardeningTest, ObjMtllibIsNeverOpened) {
  const fs::path fifo = Fifo("root/m.mtl");
  const fs::path obj = Write("root/tri.obj", "mtllib m.mtl\nmtllib /etc/passwd\nusemtl x\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  ExpectPrompt(fifo, [&] { EXPECT_EQ(LoadMesh(obj).num_triangles(), 1); });
}

TEST_F(MeshHardeningTest, ColladaReferencesAreNotRead) {
  // An image library naming a FIFO: assimp is given the mesh's bytes only and reads nothing else.
  const fs::path fifo = Fifo("root/tex.png");
  const std::string dae = R"(<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_images><image id="img"><init_from>tex.png</init_from></image></library_images>
  <library_geometries><geometry id="t"><mesh>
    <source id="p"><float_array id="pa" count="9">0 0 0 1 0 0 0 1 0</float_array>
      <technique_common><accessor source="#pa" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>0 1 2</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="S"><node id="n"><instance_geometry url="#t"/></node>
    <node id="ext"><instance_node url="other.dae#n2"/></node></visual_scene></library_visual_scenes>
  <scene><instance_visual_scene url="#S"/></scene>
</COLLADA>
)";
  const fs::path file = Write("root/tri.dae", dae);
  ExpectPrompt(fifo, [&] {
    try {
      EXPECT_EQ(LoadMesh(file).num_triangles(), 1);
    } catch (const IoError& e) {
      EXPECT_THAT(e.what(), HasSubstr("cannot load"));
    }
  });
}

/// A COLLADA tetrahedron, the seed the mutations below start from.
constexpr const char* kTetraDae = R"(<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<asset><unit meter="1"/><up_axis>Z_UP</up_axis></asset>
<library_geometries><geometry id="g"><mesh>
<source id="p"><float_array id="pa" count="12">0 0 0 1 0 0 0 1 0 0 0 1</float_array>
<technique_common><accessor source="#pa" count="4" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common></source>
<vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
<triangles count="4"><input semantic="VERTEX" source="#v" offset="0"/><p>0 2 1 0 1 3 0 3 2 1 2 3</p></triangles>
</mesh></geometry></library_geometries>
<library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene></library_visual_scenes>
<scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
)";

TEST_F(MeshHardeningTest, ColladaIsNotReadFromMemory) {
  const std::string dae = kTetraDae;
  ExpectIoError([&] { LoadMeshFromMemory(dae.data(), dae.size(), "dae"); }, "COLLADA only from files");
  EXPECT_EQ(LoadMesh(Write("root/tetra.dae", dae)).num_triangles(), 4);
}

TEST_F(MeshHardeningTest, ColladaCountsAssimpWouldTrustPastTheDataAreRefused) {
  // Each crashed (SIGSEGV) or hung assimp 5.2; they are refused before assimp reads them.
  const std::vector<std::pair<std::string, std::string>> mutations = {
      {R"(count="12")", R"(count="!1")"},             // array count not a number
      {"<p>0 2 1 ", "<p>0 2*1 "},                     // index list not numbers (hang)
      {R"(accessor source="#pa" count="4")", R"(accessor source="#pa" count="9")"},  // past the array
      {"0 0 0 1 0 0 0 1 0 0 0 1<", "0 0 0 1 0 0<"},   // array shorter than its count
      {R"(source="#pa")", R"(source="#nope")"},       // accessor of no array
      {"0 0 1</float", "0 0 x</float"},               // a value that is not a number
  };
  for (const auto& [from, to] : mutations) {
    SCOPED_TRACE(to);
    std::string dae = kTetraDae;
    ASSERT_NE(dae.find(from), std::string::npos);
    dae.replace(dae.find(from), from.size(), to);
    const fs::path p = Write("root/m.dae", dae);
    const auto start = Clock::now();
    ExpectIoError([&] { LoadMesh(p); }, "file is ");
    EXPECT_LT(Clock::now() - start, std::chrono::seconds(1));
  }
}

// assimp leaks what it parsed of a COLLADA file it rejects (the mesh_dae fuzzer's finding: a tag
// name garbled to bytes > 0x7f): a text it rejected is refused again without being parsed.
TEST_F(MeshHardeningTest, AColladaTextAssimpRejectedIsRefusedAgainWithoutParsing) {
  std::string dae = kTetraDae;
  const std::string from = R"(<param name="Y")";
  ASSERT_NE(dae.find(from), std::string::npos);
  dae.replace(dae.find(from), from.size(), "<p\xff\xff\xff\xff name=\"Y\"");
  dae.erase(dae.find("</library_geometries>"));  // and cut: assimp refuses it
  const fs::path p = Write("root/bad.dae", dae);
  std::string first, second;
  try { LoadMesh(p); } catch (const IoError& e) { first = e.what(); }
  try { LoadMesh(p); } catch (const IoError& e) { second = e.what(); }
  ASSERT_FALSE(first.empty()) << "assimp read it";
  EXPECT_THAT(first, ::testing::Not(HasSubstr("rejected this file before")));
  EXPECT_THAT(second, HasSubstr("the dae importer rejected this file before"));
  EXPECT_EQ(LoadMesh(Write("root/good.dae", std::string(kTetraDae))).num_triangles(), 4);
}

// ---- defect 3: only regular files, bounded in size ---------------------------------------

TEST_F(MeshHardeningTest, FifoMeshFileIsRefusedWithoutBlocking) {
  const fs::path fifo = Fifo("root/pipe.stl");
  ExpectPrompt(fifo, [&] { ExpectIoError([&] { LoadMesh(fifo); }, "is not a regular file"); });
}

TEST_F(MeshHardeningTest, FifoGltfBufferIsRefusedWithoutBlocking) {
  const fs::path fifo = Fifo("root/tri.bin");
  const fs::path gltf = Write("root/tri.gltf", TriangleGltf(UriBuffer("tri.bin")));
  ExpectPrompt(fifo, [&] { ExpectIoError([&] { LoadMesh(gltf); }, "must name a regular file"); });
}

TEST_F(MeshHardeningTest, DeviceFileIsRefused) {
  if (!fs::exists("/dev/zero")) GTEST_SKIP() << "no /dev/zero";
  ExpectIoError([&] { LoadMesh("/dev/zero"); }, "");
  fs::create_symlink("/dev/zero", dir_ / "root/zero.stl");
  ExpectIoError([&] { LoadMesh(dir_ / "root/zero.stl"); }, "is not a regular file");
}

TEST_F(MeshHardeningTest, FilesAndBuffersOverTheSizeLimitAreRefused) {
  const std::string obj = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  const fs::path p = Write("root/tri.obj", obj);
  MeshLoadOptions small;
  small.max_file_bytes = obj.size() - 1;
  ExpectIoError([&] { LoadMesh(p, small); }, "more than the limit");
  ExpectIoError([&] { LoadMeshFromMemory(obj.data(), obj.size(), "obj", small); }, "more than the limit");
  small.max_file_bytes = obj.size();
  EXPECT_EQ(LoadMesh(p, small).num_triangles(), 1);
  // A glTF's buffers count against the same budget.
  Write("root/tri.bin", TriangleBin());
  const std::string json = TriangleGltf(UriBuffer("tri.bin"));
  const fs::path g = Write("root/tri.gltf", json);
  MeshLoadOptions tight;
  tight.max_file_bytes = json.size() + 43;
  ExpectIoError([&] { LoadMesh(g, tight); }, "more than the limit");
  tight.max_file_bytes = json.size() + 44;
  EXPECT_EQ(LoadMesh(g, tight).num_triangles(), 1);
}

TEST_F(MeshHardeningTest, StopTokenStopsTheLoad) {
  std::string obj;
  for (int i = 0; i < 200000; ++i) obj += "v 0 0 " + std::to_string(i) + "\n";
  obj += "f 1 2 3\n";
  StopSource source;
  source.RequestStop(StopReason::kCancelled);
  const StopToken token = source.token();
  MeshLoadOptions options;
  options.stop = &token;
  ExpectIoError([&] { LoadMeshFromMemory(obj.data(), obj.size(), "obj", options); }, "stopped (");
  const fs::path p = Write("root/big.obj", obj);
  ExpectIoError([&] { LoadMesh(p, options); }, "stopped (");
  StopSource past(Clock::now() - std::chrono::seconds(1));
  const StopToken expired = past.token();
  options.stop = &expired;
  ExpectIoError([&] { LoadMeshFromMemory(obj.data(), obj.size(), "obj", options); }, "stopped (");
}

TEST_F(MeshHardeningTest, ADeadlineStopsALoadInProgressPromptly) {
  std::string obj;
  for (int i = 0; i < 1'900'000; ++i) obj += "v 0 0 " + std::to_string(i) + "\n";
  obj += "f 1 2 3\n";
  std::string gltf = R"({"asset":{"version":"2.0"},"extras":[)";
  for (int i = 0; i < 3'000'000; ++i) gltf += i > 0 ? ",1" : "1";
  gltf += "]}";
  for (const auto& [format, bytes] : {std::pair{"obj", &obj}, std::pair{"gltf", &gltf}}) {
    SCOPED_TRACE(format);
    const auto start = Clock::now();
    StopSource source(start + std::chrono::milliseconds(20));
    const StopToken token = source.token();
    MeshLoadOptions options;
    options.stop = &token;
    ExpectIoError([&] { LoadMeshFromMemory(bytes->data(), bytes->size(), format, options); }, "stopped (deadline)");
    EXPECT_LT(Clock::now() - start, std::chrono::milliseconds(20 + 100 * static_cast<int>(::imap::testing::kTimeScale)));
  }
}

// ---- defect 7: declared counts and limits ------------------------------------------------

TEST_F(MeshHardeningTest, DeclaredCountBombsAreRefusedWithoutAllocating) {
  std::string stl(80, ' ');
  Append(stl, std::uint32_t{0xFFFFFFFF});
  stl += std::string(50, '\0');
  const std::string big_accessor =
      R"({"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],)"
      R"("buffers":[{"byteLength":36}],"bufferViews":[{"buffer":0,"byteLength":36}],)"
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":1000000000,"type":"VEC3"}]})";
  const std::string big_buffer =
      R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":4000000000,"uri":"data:;base64,AAAA"}],)"
      R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],)"
      R"("bufferViews":[{"buffer":0,"byteLength":36}],)"
      R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}]})";
  const std::vector<std::pair<std::string, std::string>> bombs = {
      {"ply", "ply\nformat binary_little_endian 1.0\nelement vertex 50000000\nproperty float x\n"
              "property float y\nproperty float z\nelement face 50000000\n"
              "property list uchar int vertex_indices\nend_header\n"},
      {"ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
              "property float z\nelement face 1\nproperty list uint int vertex_indices\nend_header\n"
              "0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n"},
      {"ply", "ply\nformat ascii 1.0\nelement face 50000000\nend_header\n"},
      {"ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
              "property float z\nelement junk 2000000000\nproperty list uint float data\nend_header\n"
              "0 0 0\n1 0 0\n0 1 0\n"},
      {"off", "OFF\n50000000 50000000 0\n0 0 0\n"},
      {"off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2000000000 0 1 2\n"},
      {"stl", stl},
      {"glb", Glb(big_accessor, TriangleBin())},
      {"gltf", big_buffer},
  };
  const long long before = PeakRss();
  for (int repeat = 0; repeat < 20; ++repeat) {
    for (const auto& [format, bytes] : bombs) {
      SCOPED_TRACE(format + ": " + bytes.substr(0, 60));
      const auto start = Clock::now();
      ExpectIoError([&] { LoadMeshFromMemory(bytes.data(), bytes.size(), format); }, "cannot load");
      EXPECT_LT(Clock::now() - start, std::chrono::seconds(1));
    }
  }
  EXPECT_LT(PeakRss() - before, 64ll << 20) << "peak RSS grew";
}

TEST_F(MeshHardeningTest, TriangleAndVertexLimitsAreConfigurable) {
  const MeshLoadOptions defaults;
  EXPECT_EQ(defaults.max_triangles, 2'000'000);
  EXPECT_EQ(defaults.max_vertices, 2'000'000);
  const std::string off =
      "OFF\n8 6 0\n0 0 0\n1 0 0\n0 1 0\n1 1 0\n0 0 1\n1 0 1\n0 1 1\n1 1 1\n"
      "4 0 2 3 1\n4 4 5 7 6\n4 0 1 5 4\n4 2 6 7 3\n4 1 3 7 5\n4 0 4 6 2\n";
  MeshLoadOptions o;
  o.max_triangles = 11;
  ExpectIoError([&] { LoadMeshFromMemory(off.data(), off.size(), "off", o); }, "(the triangle limit)");
  o.max_triangles = 12;
  EXPECT_EQ(LoadMeshFromMemory(off.data(), off.size(), "off", o).num_triangles(), 12);
  o.max_vertices = 7;
  ExpectIoError([&] { LoadMeshFromMemory(off.data(), off.size(), "off", o); }, "(the vertex limit)");
  for (const auto& [format, name] : {std::pair{MeshFormat::kStl, "stl"}, std::pair{MeshFormat::kObj, "obj"},
                                     std::pair{MeshFormat::kPly, "ply"}, std::pair{MeshFormat::kGlb, "glb"}}) {
    SCOPED_TRACE(name);
    const Mesh cube = LoadMeshFromMemory(off.data(), off.size(), "off");
    const std::string bytes = SaveMeshToMemory(cube, format);
    MeshLoadOptions t;
    t.max_triangles = 11;
    ExpectIoError([&] { LoadMeshFromMemory(bytes.data(), bytes.size(), name, t); }, "(the triangle limit)");
  }
  MeshLoadOptions bad;
  bad.max_triangles = 0;
  EXPECT_THROW(LoadMeshFromMemory(off.data(), off.size(), "off", bad), InvalidArgument);
}

TEST_F(MeshHardeningTest, GltfInstancingIsCappedByTheTriangleLimit) {
  const std::string b64 = "AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA=";
  const std::string buffer = R"({"byteLength":44,"uri":"data:application/octet-stream;base64,)" + b64 + R"("})";
  // A root with 2000 children, each an instance of the one-triangle mesh.
  std::string nodes = R"([{"children":[)";
  for (int i = 1; i <= 2000; ++i) {
    if (i > 1) nodes += ',';
    nodes += std::to_string(i);
  }
  nodes += "]}";
  for (int i = 1; i <= 2000; ++i) nodes += R"(,{"mesh":0,"translation":[)" + std::to_string(i) + ",0,0]}";
  nodes += "]";
  const std::string many = TriangleGltf(buffer, nodes);
  EXPECT_EQ(LoadMeshFromMemory(many.data(), many.size(), "gltf").num_triangles(), 2000);
  MeshLoadOptions o;
  o.max_triangles = 1999;
  ExpectIoError([&] { LoadMeshFromMemory(many.data(), many.size(), "gltf", o); }, "the triangle limit");
  // A node DAG doubling at each of 20 levels (2^20 instances) is not a tree: refused at once.
  std::string dag = "[";
  for (int i = 0; i < 20; ++i) dag += R"({"mesh":0,"children":[)" + std::to_string(i + 1) + "," + std::to_string(i + 1) + "]},";
  dag += R"({"mesh":0}])";
  const std::string bomb = Glb(TriangleGltf(R"({"byteLength":44})", dag), TriangleBin());
  const auto start = Clock::now();
  ExpectIoError([&] { LoadMeshFromMemory(bomb.data(), bomb.size(), "glb"); }, "more than one parent");
  EXPECT_LT(Clock::now() - start, std::chrono::seconds(1));
  // Listing a root many times would instance its whole tree once per listing: refused.
  std::string roots = "[";
  for (int i = 0; i < 3000; ++i) roots += (i > 0 ? ",0" : "0");
  roots += "]";
  const std::string repeated = TriangleGltf(buffer, nodes, roots);
  ExpectIoError([&] { LoadMeshFromMemory(repeated.data(), repeated.size(), "gltf"); }, "more than once");
}

// ---- defect 13: mutated files --------------------------------------------------------------

TEST_F(MeshHardeningTest, EveryMalformedReproducerGivesAQuickCleanResult) {
  IMAP_REQUIRE_SHARED_DATA(data);
  const fs::path dir = data / "malformed";
  if (!fs::is_directory(dir)) GTEST_SKIP() << dir << " not found";
  int files = 0;
  const long long before = PeakRss();
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.path().extension() != ".bin") continue;
    const std::string format = name.substr(0, name.find('-'));
    SCOPED_TRACE(name);
    std::ifstream in(entry.path(), std::ios::binary);
    const std::string bytes((std::istreambuf_iterator<char>(in)), {});
    const auto start = Clock::now();
    ExpectCleanResult(bytes, format);
    EXPECT_LT(Clock::now() - start, std::chrono::seconds(2));
    ++files;
  }
  EXPECT_GE(files, 7);
  EXPECT_LT(PeakRss() - before, 64ll << 20) << "peak RSS grew";
}

/// Small valid files of every format our parsers read.
std::vector<std::pair<std::string, std::string>> SmallValidFiles() {
  Mesh tet;
  tet.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  tet.triangles = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  std::vector<std::pair<std::string, std::string>> out;
  out.emplace_back("stl", SaveMeshToMemory(tet, MeshFormat::kStl));
  out.emplace_back("obj", SaveMeshToMemory(tet, MeshFormat::kObj));
  out.emplace_back("ply", SaveMeshToMemory(tet, MeshFormat::kPly));
  out.emplace_back("glb", SaveMeshToMemory(tet, MeshFormat::kGlb));
  out.emplace_back("off", "OFF\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  out.emplace_back("ply", "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                          "property float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
                          "0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  out.emplace_back("stl", "solid t\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 0 1 0\nvertex 1 0 0\n"
                          "endloop\nendfacet\nfacet normal 0 0 0\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
                          "vertex 0 0 1\nendloop\nendfacet\nendsolid t\n");
  out.emplace_back("gltf", TriangleGltf(R"({"byteLength":44,"uri":"data:application/octet-stream;base64,)"
                                        R"(AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAAABAAIAAAA="})"));
  return out;
}

TEST_F(MeshHardeningTest, EveryTruncationOfASmallValidFileGivesIoErrorOrAValidMesh) {
  for (const auto& [format, full] : SmallValidFiles()) {
    ASSERT_GT(LoadMeshFromMemory(full.data(), full.size(), format).num_triangles(), 0) << format;
    for (std::size_t keep = 1; keep < full.size(); ++keep) {
      SCOPED_TRACE(format + " cut to " + std::to_string(keep) + " of " + std::to_string(full.size()));
      ExpectCleanResult(full.substr(0, keep), format);
    }
  }
}

TEST_F(MeshHardeningTest, EverySingleByteMutationOfASmallValidFileGivesIoErrorOrAValidMesh) {
  const char replacements[] = {'\0', '\xff', '9', '-', ' ', '\n', 'e'};
  for (const auto& [format, full] : SmallValidFiles()) {
    for (std::size_t at = 0; at < full.size(); ++at) {
      for (const char c : replacements) {
        std::string mutated = full;
        mutated[at] = c;
        SCOPED_TRACE(format + " byte " + std::to_string(at));
        ExpectCleanResult(mutated, format);
      }
    }
  }
}

}  // namespace
}  // namespace imap::geometry
