// End to end, against imapd (issue 17, defects 2, 15, 17 and the fault-injection item): the
// scenes kept are capped and the default scene cannot be clobbered; a scene cannot make the
// server read outside the models root; an unwritable cache folder is logged once and shown by
// Status; a corrupt self-collision cache (one token, a flipped bit) is logged, rebuilt and
// replaced across restarts.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "clients/client.h"
#include "protocol/error_codes.h"
#include "tests/e2e/imapd_fixture.h"
#include "tests/test_support.h"

namespace imap::e2e {
namespace {

namespace fs = std::filesystem;
namespace pc = imap::protocol;

Json Tiny(const std::string& name) {
  return Json{{"name", name}, {"environment", Json::array({{{"name", "floor"}, {"box", {2, 2, 0.02}}}})}};
}

std::vector<std::string> SceneNames(Client& c) {
  std::vector<std::string> out;
  const Json scenes = c.call("Scenes");
  for (const Json& s : scenes["scenes"]) out.push_back(s["name"].get<std::string>());
  std::sort(out.begin(), out.end());
  return out;
}

/// How long CountLog waits for the first matching line.
constexpr std::chrono::seconds kLogWait{5};

TEST(ScenesCacheTest, ScenesAreCappedAndTheDefaultSceneIsNeverClobberedOrEvicted) {
  ImapdProcess server({"--max-scenes", "3"});
  Client c = Connect(server.port());
  for (int i = 1; i <= 6; ++i) c.call("LoadScene", Json{{"scene", Tiny("s" + std::to_string(i))}});
  EXPECT_EQ(SceneNames(c), (std::vector<std::string>{"default", "s5", "s6"}));
  EXPECT_EQ(c.call("Scenes")["active"], "s6");
  std::string message;
  EXPECT_EQ(ErrorCode(c, "LoadScene", Json{{"scene", Tiny("default")}}, &message), pc::kInvalidParams);
  EXPECT_NE(message.find("\"replace\": true"), std::string::npos) << message;
  EXPECT_EQ(ErrorCode(c, "LoadScene", Json{{"scene", Tiny("s6")}}), pc::kInvalidParams);
  EXPECT_EQ(ErrorCode(c, "LoadScene", Json{{"scene", Tiny("s6")}, {"replace", "yes"}}), pc::kInvalidParams);
  EXPECT_EQ(c.call("Scenes")["active"], "s6");  // unchanged by the refusals
  EXPECT_EQ(ErrorCode(c, "LoadScene", Json{{"scene", Tiny("s6")}, {"replace", true}}), 0);
  // The default scene is still there, whole, and a file load brings it back.
  c.call("LoadScene", Json{{"file", "default.json"}});
  EXPECT_FALSE(c.call("Status")["scene"]["robots"].empty());
  EXPECT_EQ(SceneNames(c), (std::vector<std::string>{"default", "s5", "s6"}));
  // Asked explicitly, an inline scene may replace it.
  EXPECT_EQ(ErrorCode(c, "LoadScene", Json{{"scene", Tiny("default")}, {"replace", true}}), 0);
  EXPECT_TRUE(c.call("Status")["scene"]["robots"].empty());
}

TEST(ScenesCacheTest, AnInlineSceneCannotReadOutsideTheModelsRoot) {
  ImapdProcess server({"--empty-scene"});
  Client c = Connect(server.port());
  for (const Json& scene : {
           Json{{"name", "x1"}, {"objects", Json::array({{{"name", "o"}, {"mesh", "/etc/passwd"}}})}},
           Json{{"name", "x2"}, {"objects", Json::array({{{"name", "o"}, {"mesh", "../../../../../../etc/passwd"}}})}},
           Json{{"name", "x3"}, {"robots", Json::array({{{"name", "r"}, {"model", "/proc/self/environ"}}})}},
           Json{{"name", "x4"}, {"robots", Json::array({{{"name", "r"}, {"model", "/etc/passwd"}}})}},
           Json{{"name", "x5"}, {"robots", Json::array({{{"name", "r"}, {"model", "../../../../../../etc/passwd"}}})}},
       }) {
    std::string message;
    EXPECT_EQ(ErrorCode(c, "LoadScene", Json{{"scene", scene}}, &message), pc::kInvalidParams) << scene.dump();
    EXPECT_EQ(message.find("root:"), std::string::npos) << message;
    EXPECT_EQ(message.find("PATH="), std::string::npos) << message;
    EXPECT_NE(message.find("<request>:"), std::string::npos) << message;
  }
  EXPECT_TRUE(c.call("Scenes")["scenes"].empty());
}

TEST(ScenesCacheTest, AnUnwritableCacheFolderIsLoggedOnceAndShownByStatus) {
  TempDir tmp;
  { std::ofstream(tmp.path() / "plain") << "x"; }
  // Below a regular file no folder can be created, whoever runs the test (root included).
  const fs::path cache = tmp.path() / "plain" / "cache";
  ImapdProcess server({"--empty-scene", "--cache-dir", cache.string()});
  Client c = Connect(server.port());
  const Json status = c.call("Status");
  ASSERT_TRUE(status.contains("cache")) << status.dump();
  EXPECT_EQ(status["cache"]["writable"], false);
  EXPECT_NE(status["cache"]["reason"].get<std::string>().find("cannot create the folder"), std::string::npos)
      << status["cache"].dump();
  // A scene with a robot computes its self-collision matrix and fails to save it: no new line.
  const Json scene = {{"name", "one"}, {"robots", Json::array({{{"name", "jido"}, {"model", "robots/jido.json"}}})}};
  c.call("LoadScene", Json{{"scene", scene}});
  EXPECT_EQ(CountLog(server, "is not writable", kLogWait), 1u);
  EXPECT_EQ(c.call("Status")["cache"]["writable"], false);
}

/// The one self-collision cache file in `dir`/acm.
fs::path AcmFile(const fs::path& dir) {
  for (const auto& e : fs::directory_iterator(dir / "acm"))
    if (e.path().extension() == ".txt") return e.path();
  return {};
}

std::string Read(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(ScenesCacheTest, ACorruptSelfCollisionCacheIsLoggedAndRebuiltAcrossRestarts) {
  TempDir tmp;
  const Json scene = {{"name", "one"}, {"robots", Json::array({{{"name", "jido"}, {"model", "robots/jido.json"}}})}};
  std::string good;
  {
    ImapdProcess server({"--empty-scene", "--cache-dir", tmp.path().string()});
    Client c = Connect(server.port());
    c.call("LoadScene", Json{{"scene", scene}});
    EXPECT_EQ(c.call("Status")["cache"]["writable"], true);
    good = Read(AcmFile(tmp.path()));
    ASSERT_EQ(good.rfind("imap-acm ", 0), 0u) << good.substr(0, 100);
  }
  std::string flipped = good;
  flipped[flipped.find('\n') + 3] ^= 0x20;  // a letter of the first link name changes case
  for (const std::string& corrupt : {std::string("imap-acm"), flipped, std::string()}) {
    { std::ofstream(AcmFile(tmp.path()), std::ios::trunc) << corrupt; }
    ImapdProcess server({"--empty-scene", "--cache-dir", tmp.path().string()});
    Client c = Connect(server.port());
    const Json loaded = c.call("LoadScene", Json{{"scene", scene}});
    EXPECT_EQ(loaded["robots"], Json::array({"jido"}));
    EXPECT_EQ(CountLog(server, "ignored self-collision cache", kLogWait), 1u) << corrupt.substr(0, 40);
    EXPECT_EQ(Read(AcmFile(tmp.path())), good);  // rebuilt and written whole
  }
}


TEST(ScenesCacheTest, AnUnwritableRoadmapFolderIsShownByStatusAtStartUp) {
  TempDir tmp;
  { std::ofstream(tmp.path() / "roadmaps") << "x"; }  // a file where the folder should be
  ImapdProcess server({"--empty-scene", "--roadmap", "visibility_prm", "--cache-dir", tmp.path().string()});
  Client c = Connect(server.port());
  const Json cache = c.call("Status")["cache"];
  EXPECT_EQ(cache["writable"], false) << cache.dump();
  int unwritable = 0;
  for (const Json& f : cache["folders"]) {
    if (f["writable"] == false) {
      ++unwritable;
      EXPECT_EQ(f["dir"], (tmp.path() / "roadmaps").string());
    }
  }
  EXPECT_EQ(unwritable, 1) << cache.dump();
  EXPECT_EQ(CountLog(server, "is not writable", kLogWait), 1u);
}

TEST(ScenesCacheTest, ABitFlippedRoadmapCacheIsLoggedOnceAndRebuilt) {
  TempDir tmp;
  const Json scene = {{"name", "one"},
                      {"environment", Json::array({{{"name", "floor"}, {"pose", {{"xyz", {0, 0, -0.011}}}},
                                                    {"box", {6, 6, 0.02}}}})},
                      {"robots", Json::array({{{"name", "jido"}, {"model", "robots/jido.json"}}})}};
  const std::vector<std::string> args = {"--empty-scene", "--roadmap", "visibility_prm", "--cache-dir",
                                         tmp.path().string()};
  std::string good;
  fs::path file;
  {
    ImapdProcess server(args);
    Client c = Connect(server.port());
    c.call("LoadScene", Json{{"scene", scene}});
    const Json roadmaps = WaitForRoadmaps(c);
    ASSERT_EQ(roadmaps.size(), 1u);
    ASSERT_EQ(roadmaps[0]["source"], "built") << roadmaps.dump();
    for (const auto& e : fs::directory_iterator(tmp.path() / "roadmaps")) file = e.path();
    good = Read(file);
    ASSERT_GT(good.size(), 64u);
  }
  std::string flipped = good;
  flipped[flipped.size() / 2] ^= 0x01;
  { std::ofstream(file, std::ios::binary | std::ios::trunc) << flipped; }
  ImapdProcess server(args);
  Client c = Connect(server.port());
  c.call("LoadScene", Json{{"scene", scene}});
  const Json roadmaps = WaitForRoadmaps(c);
  ASSERT_EQ(roadmaps.size(), 1u);
  EXPECT_EQ(roadmaps[0]["source"], "built");
  EXPECT_NE(roadmaps[0]["message"].get<std::string>().find("checksum"), std::string::npos) << roadmaps.dump();
  EXPECT_EQ(CountLog(server, "ignored roadmap cache", kLogWait), 1u);
  EXPECT_EQ(Read(file), good);  // rebuilt (deterministic) and written whole
  EXPECT_EQ(c.call("Status")["cache"]["writable"], true);
}


/// Threads of process `pid` (/proc/<pid>/status), or -1.
int Threads(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("Threads:", 0) == 0) return std::stoi(line.substr(8));
  return -1;
}

/// Threads of `pid` once they are at most `bound`, or the count after `timeout`. A joined thread
/// can still be counted for a moment: the kernel wakes its joiner when the thread clears its id,
/// before it leaves the thread group, and a loaded machine may not run the rest of its exit at once.
int ThreadsOnceAtMost(pid_t pid, int bound, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  int n = Threads(pid);
  while (n > bound && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    n = Threads(pid);
  }
  return n;
}

TEST(ScenesCacheTest, EvictedScenesStopTheirRoadmapThreads) {
  TempDir tmp;
  ImapdProcess server({"--empty-scene", "--roadmap", "visibility_prm", "--max-scenes", "3", "--cache-dir",
                       tmp.path().string()});
  Client c = Connect(server.port());
  EXPECT_TRUE(c.call("Status")["roadmaps"].empty());
  const int before = Threads(server.pid());  // no scene, so no roadmap thread
  ASSERT_GT(before, 0);
  for (int i = 0; i < 12; ++i) {
    std::string name = "r";
    name += std::to_string(i);  // not "r" + ...: GCC 12 -Wrestrict false positive
    const Json scene = {{"name", name},
                        {"robots", Json::array({{{"name", "jido"}, {"model", "robots/jido.json"}}})}};
    c.call("LoadScene", Json{{"scene", scene}});
  }
  EXPECT_EQ(c.call("Scenes")["scenes"].size(), 3u);
  // One background roadmap thread per kept scene at most. An evicted scene's build left running
  // would hold its thread for seconds (a jido roadmap takes 2-8 s of one core, twelve share
  // the machine), far longer than the wait.
  const int after = ThreadsOnceAtMost(server.pid(), before + 3,
                                      std::chrono::milliseconds(static_cast<int>(2000 * imap::testing::kTimeScale)));
  EXPECT_LE(after, before + 3) << "threads before the scenes: " << before;
  // The active scene's build has not finished either: builds sharing the machine with it, left
  // running, would still be counted.
  const Json roadmaps = c.call("Status")["roadmaps"];
  ASSERT_EQ(roadmaps.size(), 1u) << roadmaps.dump();
  EXPECT_TRUE(roadmaps[0]["state"] == "queued" || roadmaps[0]["state"] == "building") << roadmaps.dump();
  EXPECT_GE(CountLogOnceAtLeast(server, "evicted", 9, kLogWait), 9u);
}

}  // namespace
}  // namespace imap::e2e
