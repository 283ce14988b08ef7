// Fuzz target: the robot sidecar parser (robot::ParseRobotDescription) on any JSON value;
// the text goes through protocol::ParseLine first, as a scene's inline robot would.
#include "core/common/check.h"
#include "core/robot/robot_loader.h"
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
  try {
    (void)imap::robot::ParseRobotDescription(request->params["v"], "fuzz.json");
  } catch (const imap::IoError&) {
  } catch (const imap::InvalidArgument&) {
  }
  return 0;
}
