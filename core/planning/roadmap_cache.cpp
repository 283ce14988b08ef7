#include "core/planning/roadmap_cache.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string_view>
#include <unordered_set>
#include <vector>

#include "core/common/atomic_file.h"
#include "core/common/confined_file.h"
#include "core/planning/hash.h"

namespace imap::planning {

namespace ob = ompl::base;

namespace {

constexpr char kMagic[8] = {'I', 'M', 'A', 'P', 'R', 'M', 'A', 'P'};
constexpr std::uintmax_t kMaxFileBytes = std::uintmax_t{1} << 30;
/// Counts no roadmap of ours comes near (Visibility-PRM stops at a few thousand nodes).
constexpr std::uint32_t kMaxNodes = 1u << 22;
constexpr std::uint32_t kMaxEdges = 1u << 25;

class Writer {
 public:
  template <typename T>
  void Put(const T& v) {
    const auto* p = reinterpret_cast<const char*>(&v);
    bytes_.insert(bytes_.end(), p, p + sizeof(T));
  }
  void PutBytes(const char* p, std::size_t n) { bytes_.insert(bytes_.end(), p, p + n); }
  std::vector<char>& bytes() { return bytes_; }

 private:
  std::vector<char> bytes_;
};

class Reader {
 public:
  Reader(const std::string& bytes, std::size_t end) : bytes_(bytes), end_(end) {}
  template <typename T>
  bool Get(T& v) {
    if (end_ - pos_ < sizeof(T)) return false;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  std::size_t remaining() const { return end_ - pos_; }

 private:
  const std::string& bytes_;
  std::size_t end_;
  std::size_t pos_ = 0;
};

CacheResult Rejected(const std::filesystem::path& file, std::string reason) {
  CacheResult r;
  r.status = CacheStatus::kRejected;
  r.file = file;
  r.warning = fmt::format("ignored roadmap cache {}: {}", file.string(), reason);
  r.reason = std::move(reason);
  return r;
}

}  // namespace

const char* CacheStatusName(CacheStatus status) {
  switch (status) {
    case CacheStatus::kLoaded: return "loaded";
    case CacheStatus::kSaved: return "saved";
    case CacheStatus::kBuilt: return "built";
    case CacheStatus::kMissing: return "missing";
    case CacheStatus::kRejected: return "rejected";
    case CacheStatus::kIoError: return "io_error";
  }
  return "?";
}

std::filesystem::path RoadmapCacheFile(const Roadmap& roadmap, const std::filesystem::path& dir) {
  const std::string& robot = roadmap.scene().robots()[static_cast<std::size_t>(roadmap.robot())].name;
  return dir / fmt::format("roadmap_{}_{:016x}.bin", robot, roadmap.key());
}

CacheResult SaveRoadmap(const Roadmap& roadmap, const std::filesystem::path& dir) {
  CacheResult result;
  result.file = RoadmapCacheFile(roadmap, dir);
  Writer w;
  {
    std::shared_lock lock(roadmap.mutex());
    const RoadmapGraph& g = roadmap.graph();
    const int dim = roadmap.space().dimension();
    w.PutBytes(kMagic, sizeof kMagic);
    w.Put(kRoadmapCacheVersion);
    w.Put(static_cast<std::uint64_t>(roadmap.key()));
    w.Put(static_cast<std::uint32_t>(dim));
    w.Put(static_cast<std::uint32_t>(g.num_nodes()));
    w.Put(static_cast<std::uint32_t>(g.num_edges()));
    std::vector<double> reals(static_cast<std::size_t>(dim));
    for (int i = 0; i < g.num_nodes(); ++i) {
      w.Put(static_cast<std::uint8_t>(g.is_guard(i) ? 1 : 0));
      roadmap.space().ToReals(g.state(i), reals.data());
      for (double v : reals) w.Put(v);
    }
    for (int e = 0; e < g.num_edges(); ++e) {
      w.Put(static_cast<std::uint32_t>(g.edge(e).a));
      w.Put(static_cast<std::uint32_t>(g.edge(e).b));
    }
  }
  Fnv1a h;
  h.Bytes(w.bytes().data(), w.bytes().size());
  w.Put(h.value());

  RemoveStaleTempFiles(dir);
  const std::string error =
      WriteFileAtomically(result.file, std::string_view(w.bytes().data(), w.bytes().size()));
  if (!error.empty()) {
    result.status = CacheStatus::kIoError;
    result.reason = error;
    return result;
  }
  result.status = CacheStatus::kSaved;
  return result;
}

CacheResult LoadRoadmapFile(Roadmap& roadmap, const std::filesystem::path& file) {
  CacheResult result;
  result.file = file;
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) {
    result.status = CacheStatus::kMissing;
    result.reason = "no cache file";
    return result;
  }
  std::string bytes;
  try {
    bytes = ReadRegularFile(file, "roadmap cache", kMaxFileBytes);
  } catch (const std::exception& e) {
    return Rejected(file, e.what());
  }
  constexpr std::size_t kHeader = sizeof kMagic + 4 + 8 + 4 + 4 + 4;
  if (bytes.size() < kHeader + 8) return Rejected(file, fmt::format("truncated ({} bytes)", bytes.size()));
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) return Rejected(file, "not a roadmap cache (bad magic)");
  Reader r(bytes, bytes.size() - 8);
  char magic[8];
  for (char& c : magic) r.Get(c);
  std::uint32_t version = 0, dim = 0, nodes = 0, edges = 0;
  std::uint64_t key = 0;
  r.Get(version);
  r.Get(key);
  r.Get(dim);
  r.Get(nodes);
  r.Get(edges);
  if (nodes > kMaxNodes || edges > kMaxEdges)
    return Rejected(file, fmt::format("{} nodes and {} edges exceed the limits ({} and {})", nodes, edges, kMaxNodes,
                                      kMaxEdges));
  if (version != kRoadmapCacheVersion)
    return Rejected(file, fmt::format("version {} (expected {})", version, kRoadmapCacheVersion));
  if (key != roadmap.key())
    return Rejected(file, fmt::format("key {:016x} does not match the roadmap's {:016x}", key, roadmap.key()));
  if (dim != static_cast<std::uint32_t>(roadmap.space().dimension()))
    return Rejected(file, fmt::format("dimension {} (expected {})", dim, roadmap.space().dimension()));
  const std::uint64_t body = std::uint64_t{nodes} * (1 + 8ULL * dim) + std::uint64_t{edges} * 8;
  if (body != r.remaining())
    return Rejected(file, fmt::format("truncated or padded: {} body bytes for {} nodes and {} edges, expected {}",
                                      r.remaining(), nodes, edges, body));
  std::uint64_t stored = 0;
  std::memcpy(&stored, bytes.data() + bytes.size() - 8, 8);
  Fnv1a h;
  h.Bytes(bytes.data(), bytes.size() - 8);
  if (h.value() != stored) return Rejected(file, "checksum mismatch");

  auto graph = std::make_unique<RoadmapGraph>(roadmap.space());
  const ob::StateSpacePtr& space = roadmap.space().space();
  ob::State* s = space->allocState();
  std::vector<double> reals(dim);
  std::string bad;
  for (std::uint32_t i = 0; i < nodes && bad.empty(); ++i) {
    std::uint8_t guard = 0;
    r.Get(guard);
    for (double& v : reals) r.Get(v);
    if (guard > 1) {
      bad = fmt::format("node {} has guard flag {} (expected 0 or 1)", i, guard);
      break;
    }
    if (!std::all_of(reals.begin(), reals.end(), [](double v) { return std::isfinite(v); })) {
      bad = fmt::format("node {} has a non-finite coordinate", i);
      break;
    }
    roadmap.space().FromReals(reals.data(), s);
    if (!space->satisfiesBounds(s)) {
      bad = fmt::format("node {} is outside the joint limits", i);
      break;
    }
    graph->AddNode(s, guard == 1);
  }
  space->freeState(s);
  std::unordered_set<std::uint64_t> seen;
  seen.reserve(edges);
  for (std::uint32_t e = 0; e < edges && bad.empty(); ++e) {
    std::uint32_t a = 0, b = 0;
    r.Get(a);
    r.Get(b);
    if (a >= nodes || b >= nodes || a == b) {
      bad = fmt::format("edge {} joins bad nodes {} - {}", e, a, b);
      break;
    }
    if (!seen.insert((std::uint64_t{std::min(a, b)} << 32) | std::max(a, b)).second) {
      bad = fmt::format("edge {} repeats {} - {}", e, a, b);
      break;
    }
    graph->AddEdge(static_cast<int>(a), static_cast<int>(b));
  }
  if (!bad.empty()) return Rejected(file, bad);
  roadmap.ReplaceGraph(std::move(graph));
  result.status = CacheStatus::kLoaded;
  return result;
}

CacheResult LoadRoadmap(Roadmap& roadmap, const std::filesystem::path& dir) {
  return LoadRoadmapFile(roadmap, RoadmapCacheFile(roadmap, dir));
}

CacheResult LoadOrBuildRoadmap(Roadmap& roadmap, const std::filesystem::path& dir, const StopToken& stop,
                               const ProgressCallback& progress) {
  std::string warning;
  if (!dir.empty()) {
    RemoveStaleTempFiles(dir);
    CacheResult loaded = LoadRoadmap(roadmap, dir);
    if (loaded.status == CacheStatus::kLoaded) return loaded;
    warning = loaded.warning;
  }
  const GrowStats stats = roadmap.Build(stop, progress);
  CacheResult result;
  result.status = CacheStatus::kBuilt;
  result.warning = warning;
  if (dir.empty()) return result;
  if (stats.stopped) {
    result.reason = "build stopped; not saved";
    return result;
  }
  const CacheResult saved = SaveRoadmap(roadmap, dir);
  result.file = saved.file;
  if (saved.status != CacheStatus::kSaved) {
    result.reason = "not saved: " + saved.reason;
    result.save_error = saved.reason;
  }
  return result;
}

}  // namespace imap::planning
