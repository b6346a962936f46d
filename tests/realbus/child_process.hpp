#pragma once
// A program the real-bus tests run beside themselves (a virtual drive, candump, cangen, the
// terminal), with its output in a file, stopped by a signal and reaped; killed if the test
// forgets it, so that no process outlives its scenario.
#include <sys/types.h>

#include <chrono>
#include <optional>
#include <string>
#include <vector>

namespace endoservo::realbus {

class ChildProcess {
 public:
  /// Starts argv[0] (looked up in PATH when it has no '/') with stdout and stderr appended to
  /// `log_path`. Throws std::runtime_error naming the program when it cannot be started.
  ChildProcess(std::vector<std::string> argv, std::string log_path);
  ~ChildProcess();
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  const std::string& name() const { return name_; }
  const std::string& logPath() const { return log_path_; }

  void signal(int signo);
  /// Waits for the exit up to `timeout`; the exit status (exit code, or 128 + signal), or
  /// nullopt while it still runs.
  std::optional<int> wait(std::chrono::milliseconds timeout);
  /// Signals `signo`, waits up to `timeout`, then SIGKILL; returns the exit status.
  int stop(int signo, std::chrono::milliseconds timeout);
  bool running();
  /// The last `lines` lines of the log, for failure messages.
  std::string logTail(int lines = 30) const;

 private:
  std::string name_;
  std::string log_path_;
  pid_t pid_ = -1;
  std::optional<int> status_;
};

}  // namespace endoservo::realbus
