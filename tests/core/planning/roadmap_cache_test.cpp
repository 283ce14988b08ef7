// The warm-roadmap cache is never trusted when corrupt (issue 17, defect 17 and fault
// injection): a node that is NaN or outside the joint limits, a bad edge, counts beyond bounds
// are rejected even with a valid checksum; a writer killed with SIGKILL at any moment of a save
// leaves the old cache or the new one, and the next load or build goes on from there.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/common/atomic_file.h"
#include "core/planning/hash.h"
#include "core/planning/roadmap.h"
#include "core/planning/roadmap_cache.h"
#include "planning_test_util.h"

namespace imap::planning {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::DefaultScene;

RoadmapOptions SmallOptions() {
  RoadmapOptions o;
  o.kind = RoadmapKind::kVisibilityPrm;
  o.vis_prm.max_failures = 20;
  o.densify.nodes = 30;
  o.seed = 11;
  return o;
}

fs::path TestDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("imap-roadmap-cache-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

/// The bytes of a cache file of a small roadmap of jido in the default scene, built once.
const std::string& SavedBytes() {
  static const std::string bytes = [] {
    const fs::path dir = TestDir("source");
    Roadmap roadmap(DefaultScene(), 0, SmallOptions());
    roadmap.Build();
    EXPECT_GT(roadmap.stats().nodes, 2);
    EXPECT_EQ(SaveRoadmap(roadmap, dir).status, CacheStatus::kSaved);
    std::ifstream in(RoadmapCacheFile(roadmap, dir), std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    fs::remove_all(dir);
    return ss.str();
  }();
  return bytes;
}

constexpr std::size_t kHeader = 8 + 4 + 8 + 4 + 4 + 4;

std::uint32_t U32At(const std::string& b, std::size_t at) {
  std::uint32_t v = 0;
  std::memcpy(&v, b.data() + at, 4);
  return v;
}

/// `bytes` with a recomputed trailing checksum, as an attacker or a buggy writer would leave it.
std::string Resealed(std::string bytes) {
  Fnv1a h;
  h.Bytes(bytes.data(), bytes.size() - 8);
  const std::uint64_t v = h.value();
  std::memcpy(bytes.data() + bytes.size() - 8, &v, 8);
  return bytes;
}

/// Loads `bytes` as the cache of a fresh roadmap; the roadmap must stay empty when rejected.
CacheResult LoadBytes(const std::string& bytes, const std::string& name) {
  const fs::path dir = TestDir(name);
  Roadmap roadmap(DefaultScene(), 0, SmallOptions());
  fs::create_directories(dir);
  std::ofstream(RoadmapCacheFile(roadmap, dir), std::ios::binary) << bytes;
  CacheResult r = LoadRoadmap(roadmap, dir);
  if (r.status != CacheStatus::kLoaded) {
    EXPECT_EQ(roadmap.stats().nodes, 0) << name;
  }
  fs::remove_all(dir);
  return r;
}

TEST(RoadmapCacheTest, TheSavedFileLoads) { EXPECT_EQ(LoadBytes(SavedBytes(), "ok").status, CacheStatus::kLoaded); }

TEST(RoadmapCacheTest, ANonFiniteNodeIsRejectedEvenWithAValidChecksum) {
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    std::string b = SavedBytes();
    std::memcpy(b.data() + kHeader + 1, &bad, 8);  // node 0, first coordinate
    const CacheResult r = LoadBytes(Resealed(b), "nan");
    EXPECT_EQ(r.status, CacheStatus::kRejected);
    EXPECT_THAT(r.reason, HasSubstr("node 0 has a non-finite coordinate"));
  }
}

TEST(RoadmapCacheTest, ANodeOutsideTheJointLimitsIsRejected) {
  std::string b = SavedBytes();
  const double far = 1e9;
  std::memcpy(b.data() + kHeader + 1, &far, 8);
  const CacheResult r = LoadBytes(Resealed(b), "bounds");
  EXPECT_EQ(r.status, CacheStatus::kRejected);
  EXPECT_THAT(r.reason, HasSubstr("outside the joint limits"));
}

TEST(RoadmapCacheTest, BadEdgesGuardsAndCountsAreRejected) {
  const std::string& good = SavedBytes();
  const std::uint32_t dim = U32At(good, 20), nodes = U32At(good, 24), edges = U32At(good, 28);
  ASSERT_GT(edges, 0u);
  const std::size_t first_edge = kHeader + nodes * (1 + 8 * std::size_t{dim});
  {
    std::string b = good;
    const std::uint32_t out_of_range = nodes;
    std::memcpy(b.data() + first_edge, &out_of_range, 4);
    EXPECT_THAT(LoadBytes(Resealed(b), "edge").reason, HasSubstr("edge 0 joins bad nodes"));
  }
  {
    std::string b = good;
    b[kHeader] = 7;  // node 0's guard flag
    EXPECT_THAT(LoadBytes(Resealed(b), "guard").reason, HasSubstr("guard flag 7"));
  }
  {
    std::string b = good;
    const std::uint32_t huge = 0xFFFFFFFFu;
    std::memcpy(b.data() + 24, &huge, 4);
    EXPECT_THAT(LoadBytes(Resealed(b), "count").reason, HasSubstr("exceed the limits"));
  }
  {
    std::string b = good;  // one bit flipped, checksum left alone
    b[b.size() / 2] ^= 0x04;
    EXPECT_THAT(LoadBytes(b, "flip").reason, HasSubstr("checksum"));
  }
  for (std::size_t size : {std::size_t{0}, std::size_t{1}, kHeader, good.size() - 1}) {
    const CacheResult r = LoadBytes(good.substr(0, size), "truncated");
    EXPECT_EQ(r.status, CacheStatus::kRejected) << size;
    EXPECT_THAT(r.warning, HasSubstr("ignored roadmap cache")) << size;
  }
}

TEST(RoadmapCacheTest, ASpecialFileIsNotReadAsACache) {
  const fs::path dir = TestDir("fifo");
  fs::create_directories(dir);
  Roadmap roadmap(DefaultScene(), 0, SmallOptions());
  ASSERT_EQ(::mkfifo(RoadmapCacheFile(roadmap, dir).c_str(), 0600), 0);
  const CacheResult r = LoadRoadmap(roadmap, dir);  // must not block
  EXPECT_EQ(r.status, CacheStatus::kRejected);
  EXPECT_THAT(r.reason, HasSubstr("regular file"));
  fs::remove_all(dir);
}

AtomicWriteStep g_kill_at = AtomicWriteStep::kCreated;
void KillAtStep(AtomicWriteStep step) {
  if (step == g_kill_at) ::raise(SIGKILL);
}

TEST(RoadmapCacheTest, AWriterKilledDuringASaveLeavesTheOldOrTheNewCache) {
  const fs::path dir = TestDir("kill");
  const std::string& built_bytes = SavedBytes();
  const std::uint32_t built_nodes = U32At(built_bytes, 24);
  for (AtomicWriteStep step : {AtomicWriteStep::kCreated, AtomicWriteStep::kHalfWritten, AtomicWriteStep::kWritten,
                               AtomicWriteStep::kSynced, AtomicWriteStep::kRenamed}) {
    // The old cache: the same roadmap before its build (no nodes), a valid file.
    Roadmap empty(DefaultScene(), 0, SmallOptions());
    ASSERT_EQ(SaveRoadmap(empty, dir).status, CacheStatus::kSaved);
    Roadmap built(DefaultScene(), 0, SmallOptions());
    {
      fs::path src = TestDir("kill-src");
      fs::create_directories(src);
      std::ofstream(RoadmapCacheFile(built, src), std::ios::binary) << built_bytes;
      ASSERT_EQ(LoadRoadmap(built, src).status, CacheStatus::kLoaded);
      fs::remove_all(src);
    }
    g_kill_at = step;
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      SetAtomicWriteHookForTesting(&KillAtStep);
      SaveRoadmap(built, dir);
      _exit(3);
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << static_cast<int>(step);
    // After the "restart": the file is the old one or the new one, and is trusted only as such.
    Roadmap restarted(DefaultScene(), 0, SmallOptions());
    const CacheResult r = LoadOrBuildRoadmap(restarted, dir);
    if (step == AtomicWriteStep::kRenamed) {
      EXPECT_EQ(r.status, CacheStatus::kLoaded) << r.reason;
      EXPECT_EQ(restarted.stats().nodes, static_cast<int>(built_nodes));
    } else {
      EXPECT_EQ(r.status, CacheStatus::kLoaded) << static_cast<int>(step) << ": " << r.reason;
      EXPECT_EQ(restarted.stats().nodes, 0) << static_cast<int>(step);
    }
    // The killed writer's temporary was removed on the way.
    for (const auto& e : fs::directory_iterator(dir))
      EXPECT_FALSE(IsAtomicTempName(e.path().filename().string())) << e.path();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace imap::planning
