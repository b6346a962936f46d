#pragma once
// What bench_terminal measures, whichever way the terminal is built: it runs on the slave's
// axes and LCM until stopped, and gives each period's lateness and each frame's control step.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "endoservo/axes/slave_axes.hpp"
#include "endoservo/core/config.hpp"
#include "machine_floor.hpp"

namespace endoservo::bench {

/// The control step that consumed a frame: its sequence, when the terminal had it decoded, and
/// when the step began and ended (monotonic utime).
struct FrameStep {
  int64_t sequence = -1;
  int64_t arrival_utime = 0;
  int64_t step_start_utime = 0;
  int64_t step_done_utime = 0;
  bool in_auto = false;  ///< the supervisor was in auto when the step began
};

struct TerminalTiming {
  Percentiles lateness_ms;             ///< per control period: start of the step minus its deadline
  Percentiles lateness_in_auto_ms;     ///< the same, of the periods that began in auto
  std::vector<FrameStep> frame_steps;  ///< in order
};

class TerminalUnderTest {
 public:
  virtual ~TerminalUnderTest() = default;
  virtual void start() = 0;
  /// Stops (drives stopped and disabled) and returns what was measured.
  virtual TerminalTiming stop() = 0;
};

struct TerminalDocs {
  core::ConfigDocument servo, supervisor, tracker, messaging;
};

/// The terminal on `axes`, its LCM on `lcm_url`, with the live view when `display`.
std::unique_ptr<TerminalUnderTest> makeTerminal(const TerminalDocs& docs, axes::SlaveAxes& axes,
                                                const std::string& lcm_url, bool display);

}  // namespace endoservo::bench
