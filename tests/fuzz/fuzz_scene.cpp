// Fuzz target: the scene loader on a scene document sent inline (LoadScene {"scene": ...}):
// robots, environment bodies, objects, supports, places, with the bundled models root. The
// document goes through protocol::ParseLine first, as on the wire.
#include "core/common/check.h"
#include "core/scene/scene_file.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::optional<nlohmann::json> value = imap::fuzz::AsWireValue(data, size);
  if (!value) return 0;
  imap::scene::SceneLoadOptions options;
  options.acm.samples = 50;   // robots load in milliseconds; the matrix itself is not under test
  options.acm.cache_dir.clear();
  try {
    (void)imap::scene::LoadSceneFromJson(*value, "fuzz.json",
                                         imap::fuzz::SourceDir() / "deploy" / "models", options);
  } catch (const imap::IoError&) {
  } catch (const imap::InvalidArgument&) {
  }
  return 0;
}
