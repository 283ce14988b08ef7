// Fuzz target: the warm-roadmap cache reader (planning::LoadRoadmapFile) on a file's bytes,
// for jido's roadmap in the bundled default scene. The first input byte steers two fix-ups
// so that the fuzzer gets past the header: bit 0 writes the roadmap's own key into the
// header, bit 1 recomputes the trailing FNV-1a checksum (the layout is roadmap_cache.h's).
// A file the reader accepts must describe a roadmap whose every node is a finite state
// within the space's bounds.

#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <stdexcept>
#include <vector>

#include "core/planning/hash.h"
#include "core/planning/roadmap.h"
#include "core/planning/roadmap_cache.h"
#include "core/scene/scene_file.h"
#include "fuzz_support.h"

namespace {
std::shared_ptr<const imap::scene::SceneModel> Scene() {
  static const auto scene = [] {
    imap::scene::SceneLoadOptions options;
    options.acm.samples = 200;
    options.acm.cache_dir.clear();
    const auto src = imap::fuzz::SourceDir();
    return imap::scene::LoadScene(src / "deploy" / "scenes" / "default.json", src / "deploy" / "models", options);
  }();
  return scene;
}

const std::filesystem::path& File() {
  static const std::filesystem::path file = imap::fuzz::ScratchDir("roadmap") / "roadmap.bin";
  return file;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  imap::planning::Roadmap roadmap(Scene(), 0);
  std::vector<char> bytes(data + 1, data + size);
  constexpr std::size_t kKeyOffset = 12;  // magic (8) + version (4)
  if ((data[0] & 1) && bytes.size() >= kKeyOffset + 8) {
    const std::uint64_t key = roadmap.key();
    std::memcpy(bytes.data() + kKeyOffset, &key, 8);
  }
  if ((data[0] & 2) && bytes.size() >= 8) {
    imap::planning::Fnv1a h;
    h.Bytes(bytes.data(), bytes.size() - 8);
    const std::uint64_t sum = h.value();
    std::memcpy(bytes.data() + bytes.size() - 8, &sum, 8);
  }
  std::ofstream(File(), std::ios::binary | std::ios::trunc)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  const auto result = imap::planning::LoadRoadmapFile(roadmap, File());
  if (result.status == imap::planning::CacheStatus::kLoaded) {
    const auto& space = roadmap.space();
    const auto& graph = roadmap.graph();
    std::vector<double> reals(static_cast<std::size_t>(space.dimension()));
    for (int i = 0; i < graph.num_nodes(); ++i) {
      space.ToReals(graph.state(i), reals.data());
      for (const double v : reals)
        if (!std::isfinite(v)) throw std::logic_error("an accepted roadmap cache has a non-finite node");
      if (!space.space()->satisfiesBounds(graph.state(i)))
        throw std::logic_error("an accepted roadmap cache has a node out of bounds");
    }
  }
  return 0;
}
