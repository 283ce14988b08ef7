// Crash-safe cache writes (issue 17, defect 17 and fault injection): a writer killed with
// SIGKILL at any moment leaves the old file or the new one, and its temporary is removed later;
// a folder that cannot be written is reported, not ignored.
#include "core/common/atomic_file.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>

namespace imap {
namespace {

namespace fs = std::filesystem;

fs::path TestDir(const std::string& name) {
  const fs::path dir = fs::temp_directory_path() / ("imap-atomic-" + name + "-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

std::string Read(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

int Temporaries(const fs::path& dir) {
  int n = 0;
  for (const auto& e : fs::directory_iterator(dir)) n += IsAtomicTempName(e.path().filename().string()) ? 1 : 0;
  return n;
}

TEST(AtomicFileTest, ReplacesTheFileAndLeavesNoTemporary) {
  const fs::path dir = TestDir("replace");
  const fs::path file = dir / "sub" / "c.bin";
  EXPECT_EQ(WriteFileAtomically(file, "old"), "");
  EXPECT_EQ(WriteFileAtomically(file, "new content"), "");
  EXPECT_EQ(Read(file), "new content");
  EXPECT_EQ(Temporaries(file.parent_path()), 0);
  fs::remove_all(dir);
}

TEST(AtomicFileTest, AnUnwritableFolderIsReportedAndChangesNothing) {
  const fs::path dir = TestDir("unwritable");
  // A folder below a regular file cannot be created, even by root.
  std::ofstream(dir / "plain") << "x";
  const std::string error = WriteFileAtomically(dir / "plain" / "cache" / "c.bin", "data");
  EXPECT_NE(error.find("cannot create the folder"), std::string::npos) << error;
  // A file that is itself a folder cannot be replaced: the rename fails, the temporary goes.
  fs::create_directories(dir / "taken");
  std::ofstream(dir / "taken" / "keep") << "x";
  const std::string rename_error = WriteFileAtomically(dir / "taken", "data");
  EXPECT_NE(rename_error.find("cannot rename"), std::string::npos) << rename_error;
  EXPECT_EQ(Temporaries(dir), 0);
  fs::remove_all(dir);
}

TEST(AtomicFileTest, TemporariesOfDeadWritersAreRemovedOthersKept) {
  const fs::path dir = TestDir("stale");
  const pid_t child = ::fork();
  if (child == 0) _exit(0);
  ASSERT_GT(child, 0);
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  const std::string dead = "c.bin.tmp." + std::to_string(child) + ".0";
  const std::string live = "c.bin.tmp." + std::to_string(::getpid()) + ".7";
  for (const std::string& name : {dead, live, std::string("c.bin.tmp123"), std::string("c.bin"),
                                  std::string("notes.tmp.x.1")})
    std::ofstream(dir / name) << "partial";
  EXPECT_TRUE(IsAtomicTempName(dead));
  EXPECT_FALSE(IsAtomicTempName("c.bin"));
  EXPECT_FALSE(IsAtomicTempName("notes.tmp.x.1"));
  EXPECT_EQ(RemoveStaleTempFiles(dir), 1);
  EXPECT_FALSE(fs::exists(dir / dead));
  EXPECT_TRUE(fs::exists(dir / live));             // its writer (this process) still runs
  EXPECT_TRUE(fs::exists(dir / "c.bin.tmp123"));   // an old writer's, not old enough yet
  EXPECT_TRUE(fs::exists(dir / "c.bin"));
  // With a zero age every temporary counts as stale; other files never do.
  EXPECT_EQ(RemoveStaleTempFiles(dir, std::chrono::seconds(-1)), 2);
  EXPECT_TRUE(fs::exists(dir / "c.bin"));
  EXPECT_TRUE(fs::exists(dir / "notes.tmp.x.1"));
  EXPECT_EQ(RemoveStaleTempFiles(dir / "missing"), 0);
  fs::remove_all(dir);
}

TEST(AtomicFileTest, AWriteErrorBeforeTheRenameKeepsTheOldFile) {
  // A full disk, simulated by a file size limit (write() fails with EFBIG instead of ENOSPC).
  const fs::path dir = TestDir("full");
  const fs::path file = dir / "c.bin";
  ASSERT_EQ(WriteFileAtomically(file, "old"), "");
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit limit{4096, 4096};
    ::setrlimit(RLIMIT_FSIZE, &limit);
    const std::string error = WriteFileAtomically(file, std::string(100000, 'n'));
    _exit(error.find("cannot write") != std::string::npos ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the failed write was not reported";
  EXPECT_EQ(Read(file), "old");
  EXPECT_EQ(Temporaries(dir), 0);
  fs::remove_all(dir);
}

AtomicWriteStep g_kill_at = AtomicWriteStep::kCreated;

void KillAtStep(AtomicWriteStep step) {
  if (step == g_kill_at) ::raise(SIGKILL);
}

TEST(AtomicFileTest, AWriterKilledAtAnyMomentLeavesTheOldOrTheNewFile) {
  const fs::path dir = TestDir("kill");
  const fs::path file = dir / "c.bin";
  const std::string old_text(100000, 'o');
  const std::string new_text(200000, 'n');
  for (AtomicWriteStep step : {AtomicWriteStep::kCreated, AtomicWriteStep::kHalfWritten, AtomicWriteStep::kWritten,
                               AtomicWriteStep::kSynced, AtomicWriteStep::kRenamed}) {
    ASSERT_EQ(WriteFileAtomically(file, old_text), "");
    g_kill_at = step;
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      SetAtomicWriteHookForTesting(&KillAtStep);
      WriteFileAtomically(file, new_text);
      _exit(3);  // not reached: killed at `step`
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "step " << static_cast<int>(step);
    const std::string after = Read(file);
    if (step == AtomicWriteStep::kRenamed) {
      EXPECT_EQ(after, new_text);
    } else {
      EXPECT_EQ(after, old_text) << "step " << static_cast<int>(step);
    }
    // The dead writer's temporary (all steps before the rename) is removed by the next writer.
    EXPECT_EQ(Temporaries(dir), step == AtomicWriteStep::kRenamed ? 0 : 1) << "step " << static_cast<int>(step);
    RemoveStaleTempFiles(dir);
    EXPECT_EQ(Temporaries(dir), 0) << "step " << static_cast<int>(step);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace imap
