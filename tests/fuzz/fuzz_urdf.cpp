// Fuzz target: the URDF loader (urdfdom + our model building) on XML text, meshes and
// package:// URIs resolved against the bundled models root.
#include "core/common/check.h"
#include "core/robot/robot_loader.h"
#include "fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::filesystem::path root = imap::fuzz::SourceDir() / "deploy" / "models";
  try {
    (void)imap::robot::LoadUrdfFromString(std::string(imap::fuzz::AsText(data, size)), root / "robots",
                                          imap::robot::PackageMap{root, {}}, {}, "fuzz.urdf");
  } catch (const imap::IoError&) {
  } catch (const imap::InvalidArgument&) {
  }
  return 0;
}
