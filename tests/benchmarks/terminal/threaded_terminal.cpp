// The terminal as endoservo-servo runs it (control::Terminal: control, LCM, roadmap, output and
// view threads), with the live view the app draws.
#include "endoservo/control/terminal.hpp"
#include "servo_display.hpp"
#include "terminal_under_test.hpp"

namespace endoservo::bench {
namespace {

/// Frame steps kept one by one for matching frames to RPDOs: 30 fps for an hour.
constexpr size_t kFrameStepLog = 30 * 3600;

class ThreadedTerminal : public TerminalUnderTest {
 public:
  ThreadedTerminal(const TerminalDocs& docs, axes::SlaveAxes& axes, const std::string& url, bool display)
      : terminal_(settings(docs), axes, url) {
    if (display) view_ = std::make_unique<control::ServoDisplay>("bench_terminal");
    terminal_.setView(view_.get());
  }
  void start() override { terminal_.start(); }
  TerminalTiming stop() override {
    terminal_.stop();
    const control::TerminalTimings& t = terminal_.timings();
    std::printf("  terminal's own figures: %s\n", control::describe(t).c_str());
    TerminalTiming out;
    out.lateness_ms = percentilesMs(t.period_lateness_us);
    out.lateness_in_auto_ms = percentilesMs(t.period_lateness_in_auto_us);
    for (const control::FrameStepTimes& f : t.frame_steps_log)
      out.frame_steps.push_back({f.sequence, f.arrival_utime, f.step_start_utime, f.step_done_utime, f.in_auto});
    return out;
  }

 private:
  static Percentiles percentilesMs(const control::LatencyHistogram& h) {
    Percentiles p;
    p.count = h.count();
    p.p50 = h.percentileUs(0.5) / 1000.0;
    p.p99 = h.percentileUs(0.99) / 1000.0;
    p.p9999 = h.percentileUs(0.9999) / 1000.0;
    p.max = h.maxUs() / 1000.0;
    return p;
  }

  static control::TerminalSettings settings(const TerminalDocs& docs) {
    control::TerminalSettings s =
        control::TerminalSettings::fromConfig(docs.servo, docs.supervisor, docs.tracker, docs.messaging);
    s.frame_step_log_capacity = kFrameStepLog;
    return s;
  }

  control::Terminal terminal_;
  std::unique_ptr<control::ServoDisplay> view_;
};

}  // namespace

std::unique_ptr<TerminalUnderTest> makeTerminal(const TerminalDocs& docs, axes::SlaveAxes& axes,
                                                const std::string& lcm_url, bool display) {
  return std::make_unique<ThreadedTerminal>(docs, axes, lcm_url, display);
}

}  // namespace endoservo::bench
