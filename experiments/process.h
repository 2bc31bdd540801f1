#pragma once

#include <sys/types.h>

#include <memory>
#include <string>
#include <vector>

namespace canopy::experiments {

/// Where a child process's standard streams go (empty: inherited).
struct ProcessIo {
  std::string stdin_path;           ///< Read from this file.
  std::string stdout_path;          ///< Written to this file (created or truncated).
  bool stderr_to_stdout = false;    ///< stderr joins stdout.
};

/// Starts `argv[0]` (looked up on PATH when it holds no '/') with the arguments `argv`, with no
/// shell in between, so no argument is ever interpreted. Returns the child's pid. Throws
/// std::runtime_error when it cannot be started, std::invalid_argument for an empty argv.
pid_t SpawnProcess(const std::vector<std::string>& argv, const ProcessIo& io = {});

/// Waits for the child `pid`; its exit status, or -1 when a signal ended it.
int WaitProcess(pid_t pid);

/// SpawnProcess, then WaitProcess.
int RunProcess(const std::vector<std::string>& argv, const ProcessIo& io = {});

/// While one is alive, SIGINT, SIGTERM and SIGHUP (unless ignored, as under nohup) do not end
/// this process at once: they are noted, WaitProcess and WaitAnyChild forward them to the
/// children they wait for, and the waiter ends the process with the same signal once its
/// children are gone (Reraise), so killing a batch never leaves its trials running as orphans.
class ChildSignalGuard {
 public:
  ChildSignalGuard();
  ~ChildSignalGuard();  ///< Restores the previous handlers.
  ChildSignalGuard(const ChildSignalGuard&) = delete;
  ChildSignalGuard& operator=(const ChildSignalGuard&) = delete;
  /// The signal noted since the guard was made, or 0.
  static int pending();
  /// Restores the handlers and raises the pending signal (returns when there is none).
  void Reraise();

 private:
  struct Saved;
  void Restore();
  std::unique_ptr<Saved> saved_;
};

/// Waits for any child; its pid and *status. On a pending signal (ChildSignalGuard) sends it to
/// every pid of `children` first, once. Throws std::runtime_error when waitpid fails.
pid_t WaitAnyChild(const std::vector<pid_t>& children, int* status);

}  // namespace canopy::experiments
