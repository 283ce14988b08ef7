// Fuzz target: the SRDF parser on XML text, then its names checked against a fixed robot's
// (the links and joints of corpus/srdf/toy.srdf).
#include "core/common/check.h"
#include "core/robot/srdf.h"
#include "fuzz_support.h"

#include <set>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::set<std::string> kLinks = {"base", "l1", "l2", "hand", "finger1", "finger2"};
  static const std::set<std::string> kJoints = {"j1", "j2", "f1", "f2"};
  try {
    const imap::robot::Srdf srdf = imap::robot::ParseSrdf(imap::fuzz::AsText(data, size), "fuzz.srdf");
    imap::robot::CheckSrdfNames(srdf, kLinks, kJoints, "base");
  } catch (const imap::IoError&) {
  } catch (const imap::InvalidArgument&) {
  }
  return 0;
}
