#pragma once
// The robot's side of the control loop as gmock mocks: the slave's axes, where the loop's
// messages go, and the wall clock that stamps them; the shipped settings the loop runs on; and
// a frame with a tip for the tracker.
#include <gmock/gmock.h>

#include <cstdint>
#include <opencv2/imgproc.hpp>

#include "endoservo/axes/slave_axes.hpp"
#include "endoservo/control/control_loop.hpp"
#include "endoservo/core/config.hpp"

namespace endoservo::control::testing {

class MockSlaveAxes : public axes::SlaveAxes {
 public:
  MOCK_METHOD(void, enable, (), (override));
  MOCK_METHOD(void, stop, (), (override));
  MOCK_METHOD(void, quickStop, (), (override));
  MOCK_METHOD(void, disable, (), (override));
  MOCK_METHOD(axes::CommandResult, setVelocity, (double push_pull_mm_s, double rotation_deg_s), (override));
  MOCK_METHOD(void, setClamp, (bool closed), (override));
  MOCK_METHOD(axes::SlaveState, poll, (), (override));
  MOCK_METHOD(axes::SlaveState, state, (), (const, override));
  MOCK_METHOD(void, resetFaults, (), (override));
};

class MockSink : public OutputSink {
 public:
  MOCK_METHOD(void, tipTrack, (const endoservo_lcm::tip_track_t&), (override));
  MOCK_METHOD(void, axisCommand, (const endoservo_lcm::axis_command_t&), (override));
  MOCK_METHOD(void, axisState, (const endoservo_lcm::axis_state_t&), (override));
  MOCK_METHOD(void, servoStatus, (const endoservo_lcm::servo_status_t&), (override));
  MOCK_METHOD(void, forceFeedback, (const endoservo_lcm::force_feedback_t&), (override));
};

/// What an axes layer reports sending: the velocity asked for.
inline axes::CommandResult sentAsAsked(double push_pull_mm_s, double rotation_deg_s) {
  axes::CommandResult r;
  r.push_pull_mm_s = push_pull_mm_s;
  r.rotation_deg_s = rotation_deg_s;
  return r;
}

inline core::ConfigDocument shippedConfig(const char* file) {
  return core::ConfigDocument::load(core::defaultConfigPath(file));
}
inline supervisor::Limits shippedLimits() {
  return supervisor::Limits::fromConfig(shippedConfig("supervisor.yaml").section("supervisor"));
}
inline LoopConfig shippedLoopConfig() {
  return LoopConfig::fromConfig(shippedConfig("servo.yaml").section("servo_app"));
}
inline servo::ServoParams shippedServoParams() {
  return servo::ServoParams::fromConfig(shippedConfig("servo.yaml").section("servo"));
}
inline tracking::TrackerParams shippedTrackerParams() {
  return tracking::TrackerParams::fromConfig(shippedConfig("tracker.yaml").section("tracker"));
}

/// A size x size grey frame with a dark disc (the tip) at (cx, cy).
inline cv::Mat frameWithTip(int size, double cx, double cy) {
  cv::Mat m(size, size, CV_8UC1, cv::Scalar(200));
  cv::circle(m, cv::Point(static_cast<int>(cx), static_cast<int>(cy)), 8, cv::Scalar(30), cv::FILLED);
  return m;
}

}  // namespace endoservo::control::testing
