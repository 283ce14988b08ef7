// Fuzz target: the scene loader on a scene document sent inline (LoadScene {"scene": ...}):
// robots, environment bodies, objects, supports, places, with the bundled models root. The
// document goes through protocol::ParseLine first, as on the wire.
#include "core/common/check.h"
#include "core/scene/scene_file.h"
#include "fuzz_support.h"
#include "protocol/message.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace p = imap::protocol;
  const std::string line = "{\"jsonrpc\":\"2.0\",\"id\":1,\"method\":\"F\",\"params\":{\"v\":" +
                           std::string(imap::fuzz::AsText(data, size)) + "}}";
  p::ParsedLine parsed = p::ParseLine(line);
  if (parsed.line_error || parsed.items.size() != 1) return 0;
  const auto* request = std::get_if<p::Request>(&parsed.items.front());
  if (!request || !request->params.is_object() || !request->params.contains("v")) return 0;
  imap::scene::SceneLoadOptions options;
  options.acm.samples = 50;   // robots load in milliseconds; the matrix itself is not under test
  options.acm.cache_dir.clear();
  try {
    (void)imap::scene::LoadSceneFromJson(request->params["v"], "fuzz.json",
                                         imap::fuzz::SourceDir() / "deploy" / "models", options);
  } catch (const imap::IoError&) {
  } catch (const imap::InvalidArgument&) {
  }
  return 0;
}
