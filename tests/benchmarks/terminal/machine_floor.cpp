#include "machine_floor.hpp"

#include <signal.h>
#include <sys/prctl.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fcntl.h>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

namespace endoservo::bench {
namespace {

/// fork + exec `argv` with stdout/stderr to `output_path` ("" = /dev/null); throws on failure.
pid_t spawn(const std::vector<std::string>& argv, const std::string& output_path) {
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork for " + argv.front() + " failed: errno " + std::to_string(errno));
  if (pid == 0) {
    prctl(PR_SET_PDEATHSIG, SIGKILL);  // a benchmark that dies leaves nothing running
    const int fd = open(output_path.empty() ? "/dev/null" : output_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
    }
    execvp(args[0], args.data());
    _exit(127);
  }
  return pid;
}

void endChild(pid_t pid) {
  if (pid <= 0) return;
  kill(pid, SIGTERM);
  waitpid(pid, nullptr, 0);
}

bool onPath(const std::string& program) {
  return std::system(("command -v " + program + " >/dev/null 2>&1").c_str()) == 0;
}

/// The value after "# NAME:" in cyclictest's summary (one thread).
bool summaryValue(const std::string& line, const std::string& name, uint64_t& value) {
  const std::string key = "# " + name + ":";
  if (line.rfind(key, 0) != 0) return false;
  std::istringstream in(line.substr(key.size()));
  if (!(in >> value)) throw std::runtime_error("cyclictest: cannot read '" + line + "'");
  return true;
}

}  // namespace

Percentiles percentilesOf(std::vector<double> v) {
  Percentiles p;
  p.count = v.size();
  if (v.empty()) return p;
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<size_t>(std::ceil(q * v.size())) - 1)]; };
  p.p50 = at(0.5);
  p.p99 = at(0.99);
  p.p9999 = at(0.9999);
  p.max = v.back();
  return p;
}

Cyclictest::Cyclictest(int priority, int period_us, int seconds, const std::string& output_path)
    : output_path_(output_path) {
  if (!onPath("cyclictest"))
    throw std::runtime_error("cyclictest is not installed (Debian package rt-tests): the machine's floor cannot be measured");
  // -h: a histogram of 1 us buckets up to 30 ms, from which the p99.99 is read.
  pid_ = spawn({"cyclictest", "-m", "-p", std::to_string(priority), "-t", "1", "-i", std::to_string(period_us), "-D",
                std::to_string(seconds), "-q", "-h", "30000"},
               output_path);
}

Cyclictest::~Cyclictest() { endChild(pid_); }

Cyclictest::Result Cyclictest::finish() {
  int status = 0;
  if (waitpid(pid_, &status, 0) != pid_) throw std::runtime_error("cyclictest: waitpid failed");
  pid_ = -1;
  std::ifstream in(output_path_);
  std::stringstream text;
  text << in.rdbuf();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("cyclictest ended with status " + std::to_string(status) + ": " + text.str().substr(0, 400));
  return parseCyclictest(text.str());
}

Cyclictest::Result parseCyclictest(const std::string& text) {
  Cyclictest::Result r;
  std::vector<std::pair<uint64_t, uint64_t>> buckets;  // (latency us, count)
  uint64_t avg_us = 0, max_us = 0, total = 0;
  bool has_max = false;
  std::istringstream lines(text);
  for (std::string line; std::getline(lines, line);) {
    if (line.empty()) continue;
    if (line[0] != '#') {
      std::istringstream in(line);
      uint64_t us = 0, count = 0;
      if (!(in >> us >> count)) throw std::runtime_error("cyclictest: unreadable histogram line '" + line + "'");
      if (count > 0) buckets.emplace_back(us, count);
      continue;
    }
    summaryValue(line, "Total", total);
    summaryValue(line, "Avg Latencies", avg_us);
    has_max = summaryValue(line, "Max Latencies", max_us) || has_max;
    summaryValue(line, "Histogram Overflows", r.overflows);
  }
  if (!has_max || total == 0) throw std::runtime_error("cyclictest: no summary in its output (did it run?)");
  r.samples = total;
  r.avg_ms = avg_us / 1000.0;
  r.max_ms = max_us / 1000.0;
  // The p99.99: the bucket where the count reaches 99.99 % of all samples; beyond the histogram,
  // only the maximum is known, so an overflowing p99.99 is given as the maximum.
  const uint64_t wanted = static_cast<uint64_t>(std::ceil(0.9999 * total));
  uint64_t seen = 0;
  r.p9999_ms = r.max_ms;
  for (const auto& [us, count] : buckets) {
    seen += count;
    if (seen >= wanted) {
      r.p9999_ms = us / 1000.0;
      break;
    }
  }
  return r;
}

CpuHogs::CpuHogs(int count) {
  for (int i = 0; i < count; ++i) {
    const pid_t pid = fork();
    if (pid < 0) throw std::runtime_error("fork for a CPU hog failed: errno " + std::to_string(errno));
    if (pid == 0) {
      prctl(PR_SET_PDEATHSIG, SIGKILL);
      volatile uint64_t spin = 0;
      for (;;) spin = spin + 1;  // ended by SIGTERM from the destructor
    }
    pids_.push_back(pid);
  }
}

CpuHogs::~CpuHogs() {
  for (pid_t p : pids_) endChild(p);
}

VirtualDisplay::VirtualDisplay(int number) {
  if (!onPath("Xvfb")) throw std::runtime_error("Xvfb is not installed (Debian package xvfb): no X server for the live view");
  const std::string socket = "/tmp/.X11-unix/X" + std::to_string(number);
  pid_ = spawn({"Xvfb", ":" + std::to_string(number), "-screen", "0", "1280x1100x24", "-nolisten", "tcp"}, "");
  // The server is up once its socket exists (a few hundred ms).
  for (int i = 0; i < 100; ++i) {
    struct stat st {};
    if (stat(socket.c_str(), &st) == 0) {
      setenv("DISPLAY", (":" + std::to_string(number)).c_str(), 1);
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  endChild(pid_);
  throw std::runtime_error("Xvfb :" + std::to_string(number) + " did not create " + socket + " within 5 s");
}

VirtualDisplay::~VirtualDisplay() { endChild(pid_); }

}  // namespace endoservo::bench
