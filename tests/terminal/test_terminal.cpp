// The terminal's threads together: a frame is stepped as soon as it is handed over, the live
// view's e-stop reaches the supervisor, and a target that arrives while a roadmap is being
// analysed waits for it. The slave is a mock (no CAN): the supervisor sees healthy idle drives.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>

#include "endoservo/control/terminal.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/roadmap/planner.hpp"
#include "endoservo/tracking/image_view.hpp"

namespace endoservo::control {
namespace {

using ::testing::NiceMock;
using ::testing::Return;

class MockAxes : public axes::SlaveAxes {
 public:
  MockAxes() {
    axes::SlaveState s;
    s.bus_ok = true;
    ON_CALL(*this, poll()).WillByDefault(Return(s));
    ON_CALL(*this, state()).WillByDefault(Return(s));
  }
  MOCK_METHOD(void, enable, (), (override));
  MOCK_METHOD(void, stop, (), (override));
  MOCK_METHOD(void, quickStop, (), (override));
  MOCK_METHOD(void, disable, (), (override));
  MOCK_METHOD(axes::CommandResult, setVelocity, (double, double), (override));
  MOCK_METHOD(void, setClamp, (bool), (override));
  MOCK_METHOD(axes::SlaveState, poll, (), (override));
  MOCK_METHOD(axes::SlaveState, state, (), (const, override));
  MOCK_METHOD(void, resetFaults, (), (override));
};

TerminalSettings shippedSettings() {
  auto load = [](const char* f) { return core::ConfigDocument::load(core::defaultConfigPath(f)); };
  TerminalSettings s = TerminalSettings::fromConfig(load("servo.yaml"), load("supervisor.yaml"), load("tracker.yaml"),
                                                    load("messaging.yaml"));
  s.realtime = false;           // a test machine may grant SCHED_FIFO: the test must not need it
  s.frames_from_lcm = false;    // the test hands frames over itself
  s.view_every_periods = 1;
  return s;
}

/// A limit on waiting for the other threads, so that a broken hand-off fails instead of hanging.
constexpr std::chrono::seconds kGiveUp{20};

/// The live view as the operator sees it: records the snapshots, presses e-stop when asked.
class FakeView : public LiveView {
 public:
  ViewEvents show(const ViewSnapshot& s) override {
    std::lock_guard<std::mutex> lock(mutex_);
    last_ = s;
    ++shown_;
    ViewEvents ev;
    ev.estop = press_estop_;
    press_estop_ = false;
    ev.calibration = calibration_;
    calibration_.reset();
    changed_.notify_all();
    return ev;
  }
  void pressEStop() {
    std::lock_guard<std::mutex> lock(mutex_);
    press_estop_ = true;
  }
  void calibrate(const CalibratedSpacing& c) {
    std::lock_guard<std::mutex> lock(mutex_);
    calibration_ = c;
  }
  bool waitFor(const std::function<bool(const ViewSnapshot&)>& done) {
    std::unique_lock<std::mutex> lock(mutex_);
    return changed_.wait_for(lock, kGiveUp, [&] { return shown_ > 0 && done(last_); });
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  ViewSnapshot last_;
  int shown_ = 0;
  bool press_estop_ = false;
  std::optional<CalibratedSpacing> calibration_;
};

cv::Mat greyFrame() { return cv::Mat(48, 64, CV_8UC1, cv::Scalar(128)); }

/// Starts `terminal` with `view` and hands it one frame: the view has snapshots from then on.
void startWithAFrame(Terminal& terminal, FakeView& view) {
  terminal.setView(&view);
  terminal.start();
  const cv::Mat frame = greyFrame();
  terminal.offerFrame(tracking::viewOf(frame), 1, 0);
}

TEST(Terminal, AFrameHandedOverIsSteppedAtOnceAndTimed) {
  spdlog::set_level(spdlog::level::warn);
  NiceMock<MockAxes> axes;
  Terminal terminal(shippedSettings(), axes, "memq://");
  FakeView view;
  startWithAFrame(terminal, view);
  // The view shows a snapshot only once the control thread took a frame.
  ASSERT_TRUE(view.waitFor([](const ViewSnapshot& s) { return !s.frame.empty(); }));
  terminal.stop();
  const TerminalTimings& t = terminal.timings();
  EXPECT_GE(t.frame_steps, 1u);
  EXPECT_EQ(t.frame_to_step_done_us.count(), t.frame_steps);
  EXPECT_GT(t.periodic_steps, 0u);
  EXPECT_EQ(t.period_lateness_us.count(), t.periodic_steps);
}

TEST(Terminal, TheViewsEStopLatchesTheSupervisorAndShutdownStopsTheDrives) {
  spdlog::set_level(spdlog::level::warn);
  NiceMock<MockAxes> axes;
  EXPECT_CALL(axes, stop()).Times(::testing::AtLeast(1));
  EXPECT_CALL(axes, disable()).Times(::testing::AtLeast(1));
  Terminal terminal(shippedSettings(), axes, "memq://");
  FakeView view;
  startWithAFrame(terminal, view);
  ASSERT_TRUE(view.waitFor([](const ViewSnapshot& s) { return s.state == supervisor::State::kIdle; }));
  view.pressEStop();
  EXPECT_TRUE(view.waitFor([](const ViewSnapshot& s) { return s.state == supervisor::State::kEStop; }));
  terminal.stop();
  EXPECT_EQ(terminal.loop().state(), supervisor::State::kEStop);
}

TEST(Terminal, TheViewsScaleCalibrationReachesTheLoopAndItsSnapshots) {
  spdlog::set_level(spdlog::level::warn);
  NiceMock<MockAxes> axes;
  Terminal terminal(shippedSettings(), axes, "memq://");
  FakeView view;
  startWithAFrame(terminal, view);
  ASSERT_TRUE(view.waitFor([](const ViewSnapshot& s) { return s.pixel_spacing_mm == 0.0; }))
      << "no roadmap, no calibration: the scale is unknown";
  CalibratedSpacing c;
  c.distance_px = 80.0;
  c.known_length_mm = 10.0;
  c.mm_per_px = 0.125;
  view.calibrate(c);
  EXPECT_TRUE(view.waitFor([](const ViewSnapshot& s) { return s.pixel_spacing_calibrated && s.pixel_spacing_mm == 0.125; }))
      << "the calibration did not reach the loop";
  terminal.stop();
}

TEST(Terminal, ATargetWhileARoadmapIsAnalysedWaitsForIt) {
  spdlog::set_level(spdlog::level::warn);
  NiceMock<MockAxes> axes;
  std::mutex m;
  std::condition_variable cv;
  bool release = false;
  // The analysis waits for the test, then finds no vessels: the target goes on without a roadmap.
  RoadmapWorker::Analyser analyser = [&](const cv::Mat&, int64_t, double) -> RoadmapAnalysis {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return release; });
    throw roadmap::RoadmapError("no vessels in the test's roadmap");
  };
  Terminal terminal(shippedSettings(), axes, "memq://", analyser);
  FakeView view;
  startWithAFrame(terminal, view);
  terminal.offerRoadmap(greyFrame(), 2, 0.1);
  endoservo_lcm::target_t t{};
  t.action = endoservo_lcm::target_t::ACTION_SET;
  t.x_px = 30;
  t.y_px = 20;
  t.tolerance_px = 2;
  terminal.offerTarget(t);
  EXPECT_TRUE(view.waitFor(
      [](const ViewSnapshot& s) { return s.route_status == "roadmap being analysed, target planned when ready"; }));
  {
    std::lock_guard<std::mutex> lock(m);
    release = true;
  }
  cv.notify_all();
  EXPECT_TRUE(view.waitFor(
      [](const ViewSnapshot& s) { return s.route_status == "route through the target's waypoints (no roadmap)"; }));
  terminal.stop();
  EXPECT_TRUE(terminal.loop().servo().hasRoute());
  EXPECT_FALSE(terminal.loop().hasRoadmap());
}

}  // namespace
}  // namespace endoservo::control
