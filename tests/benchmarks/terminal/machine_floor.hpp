#pragma once
// What a timing benchmark of the terminal runs beside it: the machine's own wake-up floor
// (cyclictest from Debian's rt-tests, at the loop's priority and period), a busy-loop hog per
// core, and a real X server (Xvfb) for the live view. Each starts a child process and ends it
// in its destructor, so a benchmark that throws leaves nothing running.
#include <sys/types.h>

#include <cstdint>
#include <string>
#include <vector>

namespace endoservo::bench {

/// Percentiles of a set of samples (any unit); all -1 for an empty set.
struct Percentiles {
  double p50 = -1, p99 = -1, p9999 = -1, max = -1;
  size_t count = 0;
};
Percentiles percentilesOf(std::vector<double> samples);

/// cyclictest -m -p PRIORITY -t 1 -i PERIOD_US -D SECONDS -q -h HISTOGRAM_MAX_US, its output in
/// a file; finish() waits for it and reads its histogram.
class Cyclictest {
 public:
  struct Result {
    double avg_ms = -1, p9999_ms = -1, max_ms = -1;
    uint64_t samples = 0;
    uint64_t overflows = 0;  ///< wake-ups later than the histogram's range (p99.99 may be among them)
  };
  /// Throws std::runtime_error naming what failed (cyclictest missing: install rt-tests).
  Cyclictest(int priority, int period_us, int seconds, const std::string& output_path);
  ~Cyclictest();
  Cyclictest(const Cyclictest&) = delete;
  Cyclictest& operator=(const Cyclictest&) = delete;
  /// Waits for the run to end and parses it; throws std::runtime_error saying what is wrong.
  Result finish();

 private:
  pid_t pid_ = -1;
  std::string output_path_;
};

/// Parses cyclictest's histogram output (-h, -q); throws std::runtime_error naming the line.
Cyclictest::Result parseCyclictest(const std::string& text);

/// A busy loop per core at normal priority, each in a child process of its own.
class CpuHogs {
 public:
  explicit CpuHogs(int count);
  ~CpuHogs();
  CpuHogs(const CpuHogs&) = delete;
  CpuHogs& operator=(const CpuHogs&) = delete;

 private:
  std::vector<pid_t> pids_;
};

/// Xvfb on display :NUMBER; sets DISPLAY for this process once the server accepts clients.
class VirtualDisplay {
 public:
  /// Throws std::runtime_error if Xvfb is missing or does not come up within a few seconds.
  explicit VirtualDisplay(int number);
  ~VirtualDisplay();
  VirtualDisplay(const VirtualDisplay&) = delete;
  VirtualDisplay& operator=(const VirtualDisplay&) = delete;

 private:
  pid_t pid_ = -1;
};

}  // namespace endoservo::bench
