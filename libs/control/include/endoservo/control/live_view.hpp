#pragma once
// What the live view draws and what the operator does in it, apart from the loop: the control
// thread copies a snapshot of the loop's state (fillSnapshot), the view's own thread draws it
// and hands the operator's clicks, boxes and e-stop key back (Terminal).
#include <atomic>
#include <functional>
#include <optional>
#include <string>
#include <thread>

#include <opencv2/core.hpp>

#include "endoservo/control/control_loop.hpp"
#include "endoservo/control/handoff.hpp"
#include "endoservo/control/length_calibration.hpp"

namespace endoservo::control {

/// The loop's state as the live view shows it.
struct ViewSnapshot {
  cv::Mat frame;                                   ///< the latest frame (grey or 3-channel)
  servo::Route route;                              ///< the servo's route in that frame
  std::optional<tracking::TrackResult> track;
  servo::PointPx next_point_px = servo::PointPx::Zero();  ///< the route point the servo aims at
  servo::Phase servo_phase = servo::Phase::kNoTarget;
  double target_error_px = -1.0;
  double pixel_spacing_mm = 0.0;       ///< ControlLoop::pixelSpacingMm(): 0 when not known
  bool pixel_spacing_calibrated = false;  ///< that spacing is the operator's calibration
  supervisor::State state = supervisor::State::kIdle;
  supervisor::Reason reason = supervisor::Reason::kNone;
  std::string reason_text;
  std::string route_status;                        ///< ControlLoop::routeStatus()
  std::optional<endoservo_lcm::force_reading_t> force;
  axes::SlaveState slave;
  double command_push_mm_s = 0.0;
  double command_rotation_deg_s = 0.0;
  double speed_scale = 1.0;
  supervisor::Limits limits{};
  LinkReport link;                                 ///< the master link: delay, losses
  supervisor::LinkGrade link_grade = supervisor::LinkGrade::kNone;
};

/// The panel's line on the master link, e.g. "link 42.0 ms one way, 0 lost (ok)", or "link --
/// (no master command)"; with the grade in words above the warning.
std::string linkLine(const ViewSnapshot& snapshot);

/// The panel's line on the tip track: its status and the tracker's reason for it, e.g.
/// track lost ("lost: the candidate was refused, off the planned route"), or "track -- (drag a
/// box on the tip)" before any box.
std::string trackLine(const ViewSnapshot& snapshot);

/// Copies the loop's state and `frame` into `snapshot` (its buffers reused when the sizes are
/// the same); `route` is the route to draw (ControlLoop::routeInLiveFrame()).
void fillSnapshot(ViewSnapshot& snapshot, const ControlLoop& loop, const cv::Mat& frame, const servo::Route& route);

/// What the operator did in the live view since the last look.
struct ViewEvents {
  std::optional<tracking::Box> box;        ///< a box the operator dragged
  std::optional<servo::PointPx> target;    ///< a point the operator clicked
  bool estop = false;                      ///< the e-stop key was pressed
  std::optional<CalibratedSpacing> calibration;  ///< a known length clicked: the image scale
};

/// A live view (the app's X11 window, or a test's): called on the view's own thread.
class LiveView {
 public:
  virtual ~LiveView() = default;
  /// Draws `snapshot`; returns what the operator did since the last call.
  virtual ViewEvents show(const ViewSnapshot& snapshot) = 0;
};

/// A live view on a thread of its own, at normal priority: the loop's thread fills a snapshot
/// now and then (fillSnapshot(snapshot(), ...); publish()) and never waits for the drawing; the
/// view thread draws the newest one and hands what the operator did to `on_events` (on the
/// view thread). A view that throws (the X server went away) is closed, saying why; the loop
/// runs on.
class LiveViewThread {
 public:
  using OnEvents = std::function<void(const ViewEvents&)>;
  /// Starts the thread; `view` must outlive this object.
  LiveViewThread(LiveView& view, OnEvents on_events);
  /// Stops the thread.
  ~LiveViewThread();
  LiveViewThread(const LiveViewThread&) = delete;
  LiveViewThread& operator=(const LiveViewThread&) = delete;

  /// The loop's thread: the snapshot to fill, then publish().
  ViewSnapshot& snapshot() { return slot_.writeSlot(); }
  void publish() { slot_.publish(); }
  /// One other thread (the terminal's LCM thread): the latest frame, copied. Once frames come
  /// this way, the view draws the newest of them under each snapshot, and the loop's thread
  /// copies no image (fillSnapshot with an empty frame).
  void offerFrame(const cv::Mat& frame);

 private:
  void run();
  LiveView& view_;
  OnEvents on_events_;
  LatestSlot<ViewSnapshot> slot_;
  LatestSlot<cv::Mat> frames_;
  std::atomic<bool> frames_offered_{false};
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

}  // namespace endoservo::control
