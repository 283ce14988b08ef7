// Fuzz target: the robot sidecar parser (robot::ParseRobotDescription) on any JSON value;
// the text goes through protocol::ParseLine first, as a scene's inline robot would.
#include "core/common/check.h"
#include "core/robot/robot_loader.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::optional<nlohmann::json> value = imap::fuzz::AsWireValue(data, size);
  if (!value) return 0;
  try {
    (void)imap::robot::ParseRobotDescription(*value, "fuzz.json");
  } catch (const imap::IoError&) {
  } catch (const imap::InvalidArgument&) {
  }
  return 0;
}
