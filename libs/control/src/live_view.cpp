#include "endoservo/control/live_view.hpp"

#include <chrono>
#include <cstdio>

#include "endoservo/core/log.hpp"

namespace endoservo::control {

void fillSnapshot(ViewSnapshot& s, const ControlLoop& loop, const cv::Mat& frame, const servo::Route& route) {
  frame.copyTo(s.frame);
  s.route = route;
  s.track = loop.lastTrack();
  s.next_point_px = loop.lastServoOutput().next_point_px;
  s.servo_phase = loop.lastServoOutput().phase;
  s.target_error_px = loop.lastServoOutput().target_error_px;
  s.pixel_spacing_mm = loop.pixelSpacingMm();
  s.pixel_spacing_calibrated = loop.pixelSpacingCalibrated();
  s.state = loop.state();
  s.reason = loop.supervisor().lastReason();
  s.reason_text = loop.supervisor().lastReasonText();
  s.route_status = loop.routeStatus();
  s.force = loop.lastForce();
  s.slave = loop.lastSlaveState();
  s.command_push_mm_s = loop.lastCommand().push_mm_s;
  s.command_rotation_deg_s = loop.lastCommand().rotation_deg_s;
  s.speed_scale = loop.lastCommand().speed_scale;
  s.limits = loop.supervisor().limits();
  s.link = loop.linkReport(loop.lastSnapshotUtime());
  s.link_grade = loop.lastCommand().link;
}

std::string linkLine(const ViewSnapshot& s) {
  if (!s.link.has_command) return "link -- (no master command)";
  char text[96];
  std::snprintf(text, sizeof text, "link %.1f ms one way, %d lost (%s)", s.link.delay_us / 1000.0,
                s.link.lost_recent,
                s.link_grade == supervisor::LinkGrade::kLate      ? "over the limit: hold"
                : s.link_grade == supervisor::LinkGrade::kWarning ? "slow: warning"
                                                                  : supervisor::toString(s.link_grade));
  return text;
}

std::string trackLine(const ViewSnapshot& s) {
  if (!s.track) return "track -- (drag a box on the tip)";
  std::string line = std::string("track ") + tracking::toString(s.track->status);
  if (s.track->status_text != nullptr && *s.track->status_text != '\0')
    line += std::string(" (\"") + s.track->status_text + "\")";
  return line;
}

namespace {
/// The view redraws this often (frames come at most every 33 ms).
constexpr std::chrono::milliseconds kViewPeriod{15};
}  // namespace

LiveViewThread::LiveViewThread(LiveView& view, OnEvents on_events)
    : view_(view), on_events_(std::move(on_events)), thread_([this] { run(); }) {}

LiveViewThread::~LiveViewThread() {
  stop_ = true;
  thread_.join();
}

void LiveViewThread::offerFrame(const cv::Mat& frame) {
  frame.copyTo(frames_.writeSlot());
  frames_.publish();
  frames_offered_.store(true, std::memory_order_release);
}

void LiveViewThread::run() {
  bool have = false;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (slot_.take()) have = true;
    // The newest offered frame under the snapshot (a header: the pixels stay in the frame
    // slot, which only this thread reads).
    if (frames_offered_.load(std::memory_order_acquire)) {
      frames_.take();
      slot_.readSlot().frame = frames_.readSlot();
    }
    if (have && !slot_.readSlot().frame.empty()) {
      try {
        const ViewEvents ev = view_.show(slot_.readSlot());
        if (on_events_) on_events_(ev);
      } catch (const std::exception& e) {
        spdlog::error("live view: {}; the view is closed, the loop runs on", e.what());
        return;
      }
    }
    std::this_thread::sleep_for(kViewPeriod);
  }
}

}  // namespace endoservo::control
