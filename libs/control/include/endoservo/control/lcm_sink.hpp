#pragma once
// OutputSink onto LCM: the loop's messages published on the configured channels, on a live bus
// and/or into a log (LCM's file:// provider), and the run's inputs into the log as well.
#include <memory>
#include <mutex>
#include <vector>

#include "endoservo/control/control_loop.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"

namespace endoservo::control {

class LcmSink : public OutputSink {
 public:
  explicit LcmSink(messaging::Channels channels) : channels_(std::move(channels)) {}
  /// Every message goes to each bus added (not owned; must outlive the sink).
  void addBus(messaging::Bus* bus) { buses_.push_back(bus); }

  void tipTrack(const endoservo_lcm::tip_track_t& m) override { publish(channels_.tip_track, m); }
  void axisCommand(const endoservo_lcm::axis_command_t& m) override { publish(channels_.axis_command, m); }
  void axisState(const endoservo_lcm::axis_state_t& m) override { publish(channels_.axis_state, m); }
  void servoStatus(const endoservo_lcm::servo_status_t& m) override { publish(channels_.servo_status, m); }
  void forceFeedback(const endoservo_lcm::force_feedback_t& m) override {
    publish(channels_.force_feedback, m);
  }
  template <typename T>
  void publish(const std::string& channel, const T& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (messaging::Bus* b : buses_) b->publish(channel, m);
  }
  const messaging::Channels& channels() const { return channels_; }

 private:
  messaging::Channels channels_;
  std::vector<messaging::Bus*> buses_;
  std::mutex mutex_;
};

}  // namespace endoservo::control
