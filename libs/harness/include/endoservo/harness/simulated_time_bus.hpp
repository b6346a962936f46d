#pragma once
// A can::Bus whose waits pass in simulated time: receive(timeout) advances the SimulatedClock
// tick by tick (which steps the simulated drives) until a frame is there or the timeout has
// passed in that clock's time. The terminal's CANopen master runs unchanged on it: its SDO
// transfers, boot-up and enable waits take the simulated time they would take on a real bus.
#include <memory>

#include "endoservo/can/bus.hpp"
#include "endoservo/core/clock.hpp"

namespace endoservo::harness {

class SimulatedTimeBus : public can::Bus {
 public:
  /// `inner` (an endpoint of an in-process bus) and `clock` must outlive this.
  SimulatedTimeBus(can::Bus& inner, core::SimulatedClock& clock) : inner_(inner), clock_(clock) {}

  void send(const can::Frame& frame, std::chrono::microseconds /*timeout*/) override {
    // The in-process bus never has to wait for room.
    inner_.send(frame, std::chrono::microseconds(0));
  }
  std::optional<can::Frame> receive(std::chrono::microseconds timeout) override {
    std::optional<can::Frame> frame = inner_.receive(std::chrono::microseconds(0));
    if (frame || timeout.count() <= 0) return frame;
    const int64_t deadline = clock_.monotonicUtime() + timeout.count();
    while (clock_.monotonicUtime() < deadline) {
      clock_.advanceTo(std::min(deadline, clock_.monotonicUtime() + clock_.tickUs()));
      frame = inner_.receive(std::chrono::microseconds(0));
      if (frame) return frame;
    }
    return std::nullopt;
  }
  std::string name() const override { return inner_.name() + " (simulated time)"; }
  bool busOffLatched() const override { return inner_.busOffLatched(); }
  void resetBusOff() override { inner_.resetBusOff(); }
  uint64_t droppedFrameCount() const override { return inner_.droppedFrameCount(); }

 private:
  can::Bus& inner_;
  core::SimulatedClock& clock_;
};

}  // namespace endoservo::harness
