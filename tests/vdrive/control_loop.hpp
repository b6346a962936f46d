#pragma once
// The test's stand-in for the servo app's control loop: poll() and setVelocity() every period,
// integrating the velocities the axes report sending, so a test can compare where the axes
// should be with where the drives say they are. Shared by tests/vdrive and tests/realbus.
#include <chrono>
#include <functional>
#include <thread>

#include "endoservo/axes/slave_axes.hpp"
#include "endoservo/core/clock.hpp"

namespace endoservo::vdrive::testing {

/// The servo app's 100 Hz.
constexpr std::chrono::milliseconds kControlPeriod{10};

class ControlLoop {
 public:
  explicit ControlLoop(axes::SlaveAxes& axes) : axes_(axes) {}

  struct Travel {
    double push_pull_mm = 0.0;
    double rotation_deg = 0.0;
  };

  /// Commands the velocities for `duration`; returns the integral of what was sent (each
  /// command held until the next), in mm and deg.
  Travel command(double push_pull_mm_s, double rotation_deg_s, std::chrono::milliseconds duration) {
    Travel t;
    const int64_t end = core::monotonicUtime() + duration.count() * 1000;
    int64_t last = core::monotonicUtime();
    auto integrate = [&](int64_t now) {
      const double dt = (now - last) * 1e-6;
      t.push_pull_mm += sent_pp_ * dt;
      t.rotation_deg += sent_rot_ * dt;
      last = now;
    };
    while (core::monotonicUtime() < end) {
      axes_.poll();
      const axes::CommandResult r = axes_.setVelocity(push_pull_mm_s, rotation_deg_s);
      integrate(core::monotonicUtime());
      sent_pp_ = r.push_pull_mm_s;
      sent_rot_ = r.rotation_deg_s;
      std::this_thread::sleep_for(kControlPeriod);
    }
    integrate(core::monotonicUtime());
    return t;
  }

  /// Commands zero until the axes send zero and report standing still, or `timeout`; returns
  /// the travel meanwhile (like command()). The ramp-down takes as many control periods as
  /// the acceleration limit needs, however late a loaded machine runs them (the limiter caps
  /// each period's step), so it is not a fixed time.
  Travel commandStandstill(std::chrono::milliseconds timeout, bool* reached = nullptr) {
    Travel total;
    const int64_t end = core::monotonicUtime() + timeout.count() * 1000;
    bool still = false;
    while (!still && core::monotonicUtime() < end) {
      const Travel t = command(0.0, 0.0, kControlPeriod);
      total.push_pull_mm += t.push_pull_mm;
      total.rotation_deg += t.rotation_deg;
      const axes::SlaveState s = axes_.state();
      still = sent_pp_ == 0.0 && sent_rot_ == 0.0 && s.push_pull.velocity == 0.0 &&
              s.rotation.velocity == 0.0;
    }
    if (reached) *reached = still;
    return total;
  }

  /// poll() every period until `done(state)` or `timeout`; whether `done` came true.
  bool pollUntil(const std::function<bool(const axes::SlaveState&)>& done,
                 std::chrono::milliseconds timeout) {
    const int64_t end = core::monotonicUtime() + timeout.count() * 1000;
    while (core::monotonicUtime() < end) {
      if (done(axes_.poll())) return true;
      std::this_thread::sleep_for(kControlPeriod);
    }
    return false;
  }

 private:
  axes::SlaveAxes& axes_;
  double sent_pp_ = 0.0;
  double sent_rot_ = 0.0;
};

}  // namespace endoservo::vdrive::testing
