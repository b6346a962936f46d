#pragma once
// The control terminal: the loop (tracker -> servo -> supervisor -> axes) and its inputs and
// outputs, each on a thread with one job.
//
//   control   SCHED_FIFO, memory locked: takes the latest inputs, steps the loop (which writes
//             CAN and sends the drives' heartbeat), every control period, and at once when a
//             frame arrives (a frame is tracked and stepped without waiting for the period).
//   lcm       receives, checks and decodes every LCM input (a JPEG frame is decoded here) and
//             hands it on with its arrival time: frames, master commands and force readings
//             through latest-value slots, targets and tracker inits through a bounded queue,
//             roadmaps to the roadmap worker.
//   roadmap   normal priority: analyses a roadmap, and plans a target's route on it; the loop
//             swaps the result in at a step.
//   motion    normal priority: estimates the anatomy's motion against the roadmap on the newest
//             frame; the loop takes the newest estimate at a step.
//   output    normal priority: publishes what the loop queued (it never waits on LCM).
//   view      normal priority, with a live view: draws a snapshot the control thread fills
//             and hands the operator's clicks, boxes and e-stop key back (the e-stop first).
//
// Only the control thread touches the ControlLoop. Nothing it waits on is shared with another
// thread: the hand-offs are lock-free (handoff.hpp) and a frame wakes it through a semaphore.
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/axes/slave_axes.hpp"
#include "endoservo/control/control_loop.hpp"
#include "endoservo/control/handoff.hpp"
#include "endoservo/control/lcm_sink.hpp"
#include "endoservo/control/live_view.hpp"
#include "endoservo/control/motion_worker.hpp"
#include "endoservo/control/output_publisher.hpp"
#include "endoservo/control/periodic_runner.hpp"
#include "endoservo/control/roadmap_worker.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"
#include "endoservo/tracking/types.hpp"

namespace endoservo::control {

/// Everything the terminal is configured with.
struct TerminalSettings {
  LoopConfig loop;
  supervisor::Limits limits;
  servo::ServoParams servo;
  tracking::TrackerParams tracker;
  RoadmapConfig roadmap;
  messaging::Channels channels;
  /// Frames from LCM (false: the caller offers them, from a camera or a video).
  bool frames_from_lcm = true;
  /// SCHED_FIFO and locked memory for the control thread (control::enterLoopRealtime): where
  /// refused, it runs on, saying so.
  bool realtime = true;
  /// The view's snapshot every this many control periods (6 x 5 ms: 33 per second).
  int view_every_periods = 6;
  /// Frame steps whose times are kept one by one (TerminalTimings::frame_steps_log), reserved
  /// at construction so that the control thread never allocates: 0 for none (a benchmark
  /// matching frames to their CAN frames sets it).
  size_t frame_step_log_capacity = 0;

  /// From config/servo.yaml (servo_app, servo, roadmap, roadmap_motion), supervisor.yaml,
  /// tracker.yaml and messaging.yaml (channels).
  static TerminalSettings fromConfig(const core::ConfigDocument& servo_doc, const core::ConfigDocument& supervisor_doc,
                                     const core::ConfigDocument& tracker_doc,
                                     const core::ConfigDocument& messaging_doc);
};

/// The step that consumed a frame (monotonic utime).
struct FrameStepTimes {
  int64_t sequence = -1;
  int64_t arrival_utime = 0;     ///< handed over, decoded
  int64_t step_start_utime = 0;  ///< the control thread took it
  int64_t step_done_utime = 0;   ///< the step's CAN writes returned
  bool in_auto = false;          ///< the supervisor was in auto when the step began
};

/// The terminal's timing, recorded on the control thread without allocating.
struct TerminalTimings {
  /// Each periodic step's start minus its deadline, us.
  LatencyHistogram period_lateness_us{PeriodicRunner::kLatenessBucketUs, PeriodicRunner::kMaxLatenessUs};
  /// The same, of the periods that began in auto.
  LatencyHistogram period_lateness_in_auto_us{PeriodicRunner::kLatenessBucketUs, PeriodicRunner::kMaxLatenessUs};
  /// A frame's arrival (handed over, decoded) to the end of the step that used it, us.
  LatencyHistogram frame_to_step_done_us{PeriodicRunner::kLatenessBucketUs, PeriodicRunner::kMaxLatenessUs};
  uint64_t periodic_steps = 0;
  uint64_t latest_period_index = 0;  ///< the latest-starting period came after this many others
  uint64_t frame_steps = 0;
  uint64_t frames_replaced = 0;     ///< frames that a newer one replaced before the loop took them
  uint64_t events_dropped = 0;      ///< targets, tracker inits, view clicks refused by a full queue
  uint64_t outputs_dropped = 0;     ///< outgoing messages refused by a full queue
  uint64_t roadmaps_adopted = 0;
  /// The first TerminalSettings::frame_step_log_capacity frame steps, in order.
  std::vector<FrameStepTimes> frame_steps_log;
};

/// One line of the timings: counts, and lateness and frame latency as p50 / p99 / max.
std::string describe(const TerminalTimings& t);

class Terminal {
 public:
  /// The loop on `axes` (which must outlive the terminal), LCM on `lcm_url` ("" = LCM's
  /// default, "memq://" = none); roadmaps analysed by analyseRoadmap, or by `analyser` when
  /// given (a test's). Starts no thread yet.
  Terminal(const TerminalSettings& settings, axes::SlaveAxes& axes, const std::string& lcm_url,
           RoadmapWorker::Analyser analyser = {});
  /// Stops (as stop()) if still running.
  ~Terminal();
  Terminal(const Terminal&) = delete;
  Terminal& operator=(const Terminal&) = delete;

  /// A live view drawn on its own thread (not owned; set before start(), outlives the terminal).
  void setView(LiveView* view) { view_ = view; }
  /// Starts the threads.
  void start();
  /// Stops the threads; the control thread's last act stops and disables the drives
  /// (ControlLoop::shutdown). Idempotent.
  void stop();
  /// start(), then waits until `stop_flag` (a signal handler's) is set or failed(), then stop().
  void runUntil(const std::atomic<bool>& stop_flag);
  /// The control thread ended on an exception (logged; the drives were stopped and disabled).
  bool failed() const { return failed_.load(); }

  // ---- inputs, as the LCM thread hands them on ----
  // Each kind from one thread at a time: the LCM thread, or a camera's or a test's thread
  // in its place (frames when frames_from_lcm is false).
  /// A frame (copied), arrived now.
  void offerFrame(const tracking::ImageView& frame, int64_t frame_utime, int64_t sequence);
  void offerMaster(const endoservo_lcm::master_command_t& m);
  void offerForce(const endoservo_lcm::force_reading_t& f);
  void offerTarget(const endoservo_lcm::target_t& t);
  void offerTrackerInit(const tracking::Box& box);
  /// A roadmap (copied) to the roadmap worker.
  void offerRoadmap(const cv::Mat& image, int64_t utime, double pixel_spacing_mm);
  /// The live view's e-stop (any thread): the control thread wakes and steps with it at once.
  void requestEStop();

  // ---- after stop() (while running, they are the control thread's) ----
  const TerminalTimings& timings() const { return timings_; }
  const ControlLoop& loop() const { return loop_; }
  bool running() const { return control_thread_.joinable(); }

 private:
  struct FrameInput {
    cv::Mat image;
    tracking::PixelFormat format = tracking::PixelFormat::kGrey8;
    int64_t frame_utime = 0, sequence = 0, arrival_utime = 0;
  };
  template <typename T>
  struct Timed {
    T value{};
    int64_t arrival_utime = 0;
  };
  struct Event {
    enum class Kind { kTarget, kTrackerInit, kPixelSpacing } kind = Kind::kTarget;
    endoservo_lcm::target_t target{};
    tracking::Box box;
    double mm_per_px = 0.0;  ///< kPixelSpacing: the live view's calibration
  };

  void subscribe();
  void lcmThread();
  void controlThread();
  void periodStep(const PeriodicRunner::Tick& tick);
  void onWake();
  void recordFrameStep(const FrameInput& f, int64_t start_utime, int64_t done_utime, bool in_auto);
  void takeInputs();
  void takeEvents(BoundedQueue<Event>& queue);
  void adoptRoadmap();
  void handOverPlan();
  void afterStep(int64_t now_utime);
  void viewEvents(const ViewEvents& ev);
  bool pushEvent(BoundedQueue<Event>& queue, const Event& e);

  TerminalSettings settings_;
  messaging::Bus bus_;
  LcmSink lcm_sink_;
  OutputPublisher publisher_;
  ControlLoop loop_;
  RoadmapWorker roadmap_worker_;
  MotionWorker motion_worker_;
  uint64_t roadmap_number_ = 0;  ///< roadmaps adopted: numbers the motion estimates
  LiveView* view_ = nullptr;

  LatestSlot<FrameInput> frames_;
  LatestSlot<Timed<endoservo_lcm::master_command_t>> master_;
  LatestSlot<Timed<endoservo_lcm::force_reading_t>> force_;
  BoundedQueue<Event> lcm_events_;   ///< from the LCM thread
  BoundedQueue<Event> view_events_;  ///< from the view thread
  Wakeup wake_;  ///< a frame or an e-stop for the control thread
  std::atomic<bool> estop_{false};
  std::atomic<bool> frame_waiting_{false};
  std::atomic<uint64_t> frames_replaced_{0}, events_dropped_{0};

  TerminalTimings timings_;
  int64_t periods_since_snapshot_ = 0;
  std::atomic<bool> stop_{false};
  std::atomic<bool> failed_{false};
  std::unique_ptr<LiveViewThread> view_thread_;
  std::thread control_thread_, lcm_thread_;
};

}  // namespace endoservo::control
