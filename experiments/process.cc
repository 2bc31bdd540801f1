#include "experiments/process.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <iterator>
#include <memory>
#include <stdexcept>

extern char** environ;

namespace canopy::experiments {

pid_t SpawnProcess(const std::vector<std::string>& argv, const ProcessIo& io) {
  if (argv.empty()) throw std::invalid_argument("SpawnProcess: argv is empty");
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!io.stdin_path.empty()) {
    posix_spawn_file_actions_addopen(&actions, STDIN_FILENO, io.stdin_path.c_str(), O_RDONLY, 0);
  }
  if (!io.stdout_path.empty()) {
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, io.stdout_path.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
  }
  if (io.stderr_to_stdout) posix_spawn_file_actions_adddup2(&actions, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) {
    throw std::runtime_error("cannot start " + argv[0] + ": " + std::strerror(rc));
  }
  return pid;
}

namespace {

constexpr int kForwarded[] = {SIGINT, SIGTERM, SIGHUP};
volatile std::sig_atomic_t g_pending_signal = 0;
int g_guards = 0;

extern "C" void NoteSignal(int sig) { g_pending_signal = sig; }

// Sends the pending signal to `children` once per wait.
void Forward(const std::vector<pid_t>& children, bool* forwarded) {
  if (*forwarded || g_pending_signal == 0) return;
  for (pid_t c : children) ::kill(c, g_pending_signal);
  *forwarded = true;
}

// waitpid(which) (-1: any child), retried on EINTR; a pending signal goes to `children` first.
// A signal that lands between the pending check and waitpid's start is forwarded once the next
// child exits on its own: the window is a few instructions wide.
pid_t WaitForwarding(pid_t which, const std::vector<pid_t>& children, int* status) {
  bool forwarded = false;
  while (true) {
    Forward(children, &forwarded);
    const pid_t pid = ::waitpid(which, status, 0);
    if (pid >= 0) return pid;
    if (errno != EINTR) {
      throw std::runtime_error("waitpid failed: " + std::string(std::strerror(errno)));
    }
  }
}

}  // namespace

struct ChildSignalGuard::Saved {
  struct sigaction old[std::size(kForwarded)];
  bool installed[std::size(kForwarded)] = {};
};

ChildSignalGuard::ChildSignalGuard() : saved_(std::make_unique<Saved>()) {
  if (g_guards++ == 0) g_pending_signal = 0;
  struct sigaction sa {};
  sa.sa_handler = NoteSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocked waitpid returns EINTR
  for (size_t k = 0; k < std::size(kForwarded); ++k) {
    ::sigaction(kForwarded[k], nullptr, &saved_->old[k]);
    // A signal the caller ignores (SIGHUP under nohup) stays ignored.
    if (saved_->old[k].sa_handler == SIG_IGN) continue;
    ::sigaction(kForwarded[k], &sa, nullptr);
    saved_->installed[k] = true;
  }
}

void ChildSignalGuard::Restore() {
  for (size_t k = 0; k < std::size(kForwarded); ++k) {
    if (saved_->installed[k]) ::sigaction(kForwarded[k], &saved_->old[k], nullptr);
    saved_->installed[k] = false;
  }
}

ChildSignalGuard::~ChildSignalGuard() {
  Restore();
  --g_guards;
}

int ChildSignalGuard::pending() { return g_pending_signal; }

void ChildSignalGuard::Reraise() {
  const int sig = g_pending_signal;
  if (sig == 0) return;
  Restore();
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

pid_t WaitAnyChild(const std::vector<pid_t>& children, int* status) {
  return WaitForwarding(-1, children, status);
}

int WaitProcess(pid_t pid) {
  int status = 0;
  WaitForwarding(pid, {pid}, &status);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

int RunProcess(const std::vector<std::string>& argv, const ProcessIo& io) {
  return WaitProcess(SpawnProcess(argv, io));
}

}  // namespace canopy::experiments
