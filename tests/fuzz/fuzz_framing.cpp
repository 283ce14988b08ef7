// Fuzz target: the wire path of every request before a handler runs. The input is a byte
// stream cut into chunks (sizes from the first byte) and fed to the line framer; each line
// is parsed as a JSON-RPC message or batch (protocol::ParseLine), and every reply the server
// would write for it is serialised (protocol::ToLine).
#include <vector>

#include "fuzz_support.h"
#include "protocol/framing.h"
#include "protocol/message.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using imap::protocol::LineFramer;
  if (size == 0) return 0;
  const std::size_t chunk = 1 + data[0] % 97;
  std::string_view stream = imap::fuzz::AsText(data + 1, size - 1);
  LineFramer framer(4096);
  std::vector<LineFramer::Event> events;
  while (!stream.empty()) {
    const std::string_view part = stream.substr(0, chunk);
    stream.remove_prefix(part.size());
    events.clear();
    framer.Feed(part, events);
    for (const auto& event : events) {
      if (event.kind != LineFramer::Event::Kind::kLine) continue;
      imap::protocol::ParsedLine parsed = imap::protocol::ParseLine(event.line);
      if (parsed.line_error) {
        (void)imap::protocol::ToLine(*parsed.line_error);
        continue;
      }
      for (auto& item : parsed.items) {
        if (const auto* error = std::get_if<nlohmann::json>(&item)) {
          (void)imap::protocol::ToLine(*error);
        } else {
          const auto& request = std::get<imap::protocol::Request>(item);
          (void)imap::protocol::ToLine(imap::protocol::MakeResult(request.id, request.params));
        }
      }
    }
  }
  return 0;
}
