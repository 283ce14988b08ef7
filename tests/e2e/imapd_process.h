#pragma once
/// @file
/// Test helper: runs imapd as a child process on an ephemeral port (parses the
/// "listening on HOST:PORT" log line), collects its stderr log, stops it with a signal.

#include <algorithm>
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <optional>
#include <regex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace imap::e2e {

inline std::string ImapdPath() { return IMAP_E2E_IMAPD; }
inline std::string CliPath() { return IMAP_E2E_CLI; }

class ImapdProcess {
 public:
  /// Starts `imapd --listen 127.0.0.1:0 <args>` and waits for the listening line.
  explicit ImapdProcess(std::vector<std::string> args, std::chrono::seconds timeout = std::chrono::seconds(30)) {
    int fds[2];
    if (pipe(fds) != 0) throw std::runtime_error("pipe failed");
    std::vector<std::string> argv_s = {ImapdPath(), "--listen", "127.0.0.1:0"};
    // Warm roadmaps cost seconds of CPU per server start: only the tests that ask get them.
    if (std::find(args.begin(), args.end(), "--roadmap") == args.end()) {
      argv_s.insert(argv_s.end(), {"--roadmap", "none"});
    }
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;  // built before fork: the child only calls async-signal-safe functions
    for (auto& s : argv_s) argv.push_back(s.data());
    argv.push_back(nullptr);
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      dup2(fds[1], STDERR_FILENO);
      close(fds[0]);
      close(fds[1]);
      execv(argv[0], argv.data());
      _exit(127);
    }
    close(fds[1]);
    read_fd_ = fds[0];
    reader_ = std::thread([this] { ReadLog(); });
    const std::regex listening("listening on ([0-9.]+):([0-9]+)");
    std::unique_lock lock(mutex_);
    const bool ok = cv_.wait_for(lock, timeout, [&] {
      for (const auto& l : lines_) {
        std::smatch m;
        if (std::regex_search(l, m, listening)) {
          port_ = static_cast<uint16_t>(std::stoi(m[2]));
          return true;
        }
      }
      return eof_;
    });
    if (!ok || port_ == 0) {
      std::string log;
      for (const auto& l : lines_) log += l + "\n";
      lock.unlock();
      Kill();
      throw std::runtime_error("imapd did not start:\n" + log);
    }
  }

  ~ImapdProcess() { Kill(); }

  uint16_t port() const { return port_; }
  pid_t pid() const { return pid_; }

  /// Sends `signo` and waits for the exit; returns the exit code (128+sig if killed).
  int Stop(int signo = SIGTERM, std::chrono::seconds timeout = std::chrono::seconds(30)) {
    if (pid_ <= 0) return exit_code_;
    kill(pid_, signo);
    const auto until = std::chrono::steady_clock::now() + timeout;
    int status = 0;
    while (std::chrono::steady_clock::now() < until) {
      const pid_t r = waitpid(pid_, &status, WNOHANG);
      if (r == pid_) {
        pid_ = -1;
        exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
        JoinReader();
        return exit_code_;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    Kill();
    return -1;
  }

  /// Log lines so far.
  std::vector<std::string> log() const {
    std::lock_guard lock(mutex_);
    return lines_;
  }
  /// Waits until a log line matches `pattern`; true when one did.
  bool WaitForLog(const std::string& pattern, std::chrono::milliseconds timeout = std::chrono::seconds(10)) {
    const std::regex re(pattern);
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, timeout, [&] {
      for (const auto& l : lines_)
        if (std::regex_search(l, re)) return true;
      return false;
    });
  }

 private:
  void ReadLog() {
    std::string partial;
    char buf[4096];
    for (;;) {
      const ssize_t n = read(read_fd_, buf, sizeof buf);
      if (n <= 0) break;
      partial.append(buf, static_cast<std::size_t>(n));
      std::size_t nl;
      while ((nl = partial.find('\n')) != std::string::npos) {
        std::lock_guard lock(mutex_);
        lines_.push_back(partial.substr(0, nl));
        partial.erase(0, nl + 1);
        cv_.notify_all();
      }
    }
    std::lock_guard lock(mutex_);
    eof_ = true;
    cv_.notify_all();
  }
  void JoinReader() {
    if (reader_.joinable()) reader_.join();
    if (read_fd_ >= 0) close(read_fd_);
    read_fd_ = -1;
  }
  void Kill() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      int status = 0;
      waitpid(pid_, &status, 0);
      pid_ = -1;
    }
    JoinReader();
  }

  pid_t pid_ = -1;
  int read_fd_ = -1;
  uint16_t port_ = 0;
  int exit_code_ = -1;
  std::thread reader_;
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::string> lines_;
  bool eof_ = false;
};

/// Runs a shell command; returns {exit code, stdout}. stderr goes to `stderr_file` if given.
struct CommandResult {
  int exit_code = -1;
  std::string out;
};
inline CommandResult RunCommand(const std::string& command) {
  CommandResult r;
  FILE* p = popen(command.c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) r.out.append(buf, n);
  const int status = pclose(p);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

/// A fresh temporary directory, removed at destruction.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "imap_e2e_XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

}  // namespace imap::e2e
