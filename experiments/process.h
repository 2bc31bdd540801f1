#pragma once

#include <sys/types.h>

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

}  // namespace canopy::experiments
