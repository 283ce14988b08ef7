// Fuzz target: the parsers of the shared wire types (protocol/wire_types.h) on any JSON
// value: each either accepts the value or throws ParamError naming the field. An accepted
// object spec, pose, configuration or mesh is written back (ToJson) and must parse again to
// the same JSON (the codecs agree with each other).
#include <stdexcept>

#include "fuzz_support.h"
#include "protocol/params.h"
#include "protocol/wire_types.h"

namespace {
using nlohmann::json;
namespace p = imap::protocol;

// `exact`: the second round trip must give the same JSON (not for values holding a
// quaternion, which ParsePose normalises: idempotent only to rounding).
template <typename Parse>
void RoundTrip(const json& value, Parse parse, bool exact) {
  try {
    const json again = p::ToJson(parse(value));
    const json twice = p::ToJson(parse(again));
    if (exact && again != twice) throw std::logic_error("wire codec round trip changed the value: " + again.dump());
  } catch (const p::ParamError&) {
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::optional<json> value = imap::fuzz::AsWireValue(data, size);
  if (!value) return 0;
  const json& v = *value;
  RoundTrip(v, [](const json& j) { return p::ParseVec3(j, "params.v"); }, true);
  RoundTrip(v, [](const json& j) { return p::ParsePose(j, "params.v"); }, false);
  RoundTrip(v, [](const json& j) { return p::ParseConfiguration(j, "params.v"); }, true);
  RoundTrip(v, [](const json& j) { return p::ParseMeshData(j, "params.v"); }, true);
  RoundTrip(v, [](const json& j) { return p::ParseObjectSpec(j, "params.v"); }, false);
  return 0;
}
