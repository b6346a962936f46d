#pragma once
// The simulated world and the terminal's servo loop together in one process: the phantom
// renders frames and force readings from the axis positions, a master script plays the
// operator (dead-man, mode requests, handle velocities), and the ControlLoop closes the loop.
// Used by the app's --sim run (the main job), the end-to-end tests and the benchmarks, with
// hooks to inject faults.
//
// Time is the injected clock's: the steady clock (real time; the axes are then the CANopen
// stack on drives running on their own threads), or a core::SimulatedClock (every control
// period advances it, the same CANopen stack on drives stepped by the clock's ticks: a 60 s
// run takes a few seconds of CPU and is exactly repeatable). The world's physics, master,
// force and frames run on the one WorldScheduler: in real time on a thread of their own
// (runWorldOnItsOwnThread), as the real slave, camera and master console run beside the
// terminal; otherwise stepped before each control period in run()'s thread.
//
// The world hands its frames, master commands and force readings to the terminal's side
// through latest-value slots (control/handoff.hpp), as the terminal's LCM thread does; the
// terminal's side hands the world the period's switches (RunContext) the same way.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "endoservo/control/control_loop.hpp"
#include "endoservo/control/handoff.hpp"
#include "endoservo/control/periodic_runner.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/harness/simulated_slave.hpp"
#include "endoservo/harness/world_scheduler.hpp"
#include "endoservo/sim/master_script.hpp"
#include "endoservo/sim/simulator.hpp"

namespace endoservo::harness {

/// The settings of a closed-loop run (section `closed_loop` of config/sim.yaml, and the
/// `sim` section of config/sim.yaml for rates and size).
struct RunSettings {
  std::string route = "task_a";       ///< the phantom's route (branch) to the target
  double target_before_end_mm = 8.0;  ///< the target sits this far before the branch end
  double duration_s = 120.0;          ///< give up after this long
  WorldRates rates;                   ///< physics, frames, force, master
  bool breathing = false;             ///< keep the renderer's breathing motion
  bool stop_at_arrival = true;        ///< end the run once the supervisor holds at the target
  double settle_after_arrival_s = 0.5;
  double end_after_stop_s = -1.0;     ///< end this long after a stop that lasts (< 0: never)
  /// The simulated operator, after a stop because of the image (tracker low confidence or lost,
  /// stale frames or tracks), looks, releases the dead-man for a moment and presses it again:
  /// at most this many times per run (0 = never).
  int operator_resumes = 0;
  int log_frames_every = 3;           ///< frames written to the LCM log: every n-th (0 = none)
  bool log_frames_raw = false;        ///< raw pixels in the log (exact replay) instead of JPEG
};

/// What a run produced.
struct RunResult {
  bool arrived = false;
  double time_to_target_s = -1.0;     ///< from entering auto to arrival
  double final_error_px = -1.0;       ///< true tip to target at the end, px
  double final_tracked_error_px = -1.0;
  /// The same two in mm, converted with the roadmap's pixel spacing (-1 where the px one is).
  double final_error_mm = -1.0;
  double final_tracked_error_mm = -1.0;
  double max_force_n = 0.0;
  double duration_s = 0.0;
  std::string final_branch;           ///< segment the true tip ended in
  supervisor::State final_state = supervisor::State::kIdle;
  std::vector<control::Event> events;
  /// The stops (transitions into hold, fault or e-stop other than arrival), in order.
  std::vector<control::Event> stops;
  /// Transitions into hold other than arrival.
  int holds = 0;
  /// Of those, the holds for the tracker (low confidence or lost) while its box held the true
  /// tip: the box was right, the hold was not needed.
  int holds_box_right = 0;
  /// Stalls the servo detected (and pulled back from, or gave the route up after).
  int stalls = 0;
  /// Longest work of one loop period (physics, frames, loop step) and latest start in auto, ms.
  double loop_max_work_ms = 0.0;
  double loop_max_late_ms = 0.0;
  /// Route length from the true tip at the start to the target, mm: with the servo's push
  /// speed cap it gives the least time the advance can take.
  double route_to_target_mm = 0.0;
  // The route the terminal planned on the roadmap, judged against the phantom's true one.
  bool route_planned = false;
  std::string route_error;            ///< why it could not be planned
  /// The terminal rejected the target (its plan failed), in the route status's words; the
  /// run ends at once then.
  std::string plan_failure;
  int route_points = 0;
  int route_bifurcations = 0;
  int route_bifurcations_true = 0;    ///< on the phantom's route
  bool route_sides_right = false;     ///< every bifurcation's side as the phantom's
  double route_mean_px = -1.0;        ///< planned points' distance from the true centreline
  double route_max_px = -1.0;
  bool breathing = false;
  double breathing_amplitude_mm = 0.0;  ///< peak shift of the breathing motion
  /// The anatomy's motion the terminal estimated against the truth, over the live frames:
  /// largest error of the estimated position of the target, px (-1 without breathing).
  double motion_max_error_px = -1.0;
  /// Why the simulated world's thread ended the run early (empty: it did not).
  std::string world_error;
};

class ClosedLoopRun;

/// What a hook may look at and change, called once per control period (in run()'s thread)
/// before the loop steps. The switches reach the world as it makes its next frame, master
/// command and force reading (at once when it is stepped, within its own period on its thread).
struct RunContext {
  RunContext(double t, ClosedLoopRun& r) : t_s(t), run(r) {}
  double t_s = 0.0;
  ClosedLoopRun& run;
  bool deliver_frames = true;   ///< false: frames stop arriving (camera died)
  bool deliver_force = true;
  bool deliver_master = true;
  std::optional<endoservo_lcm::master_command_t> master_override;  ///< replaces the script now
};

class ClosedLoopRun {
 public:
  using Hook = std::function<void(RunContext&)>;
  using FrameHook = std::function<void(double t_s, cv::Mat& frame)>;

  /// `sim_doc`: config/sim.yaml; `servo_doc`: config/servo.yaml; `supervisor_doc`,
  /// `tracker_doc` likewise. `axes` and `clock` must outlive the run; the axes' own time must
  /// be `clock` (VirtualSlave sees to that).
  ClosedLoopRun(const core::ConfigDocument& sim_doc, const core::ConfigDocument& servo_doc,
                const core::ConfigDocument& supervisor_doc, const core::ConfigDocument& tracker_doc,
                RunSettings settings, sim::MasterScript script, axes::SlaveAxes& axes,
                core::Clock& clock, control::OutputSink& sink);
  ~ClosedLoopRun();

  void setHook(Hook h) { hook_ = std::move(h); }
  /// Called with each frame as rendered, before it is delivered (on the world's thread when it
  /// has one): a fault may change it.
  void setFrameHook(FrameHook h) { frame_hook_ = std::move(h); }
  /// Called with each frame delivered to the terminal (on the world's thread when it has one):
  /// the live view's frames.
  void setFrameObserver(std::function<void(const cv::Mat&)> f) { frame_observer_ = std::move(f); }
  /// The wire's axes as the drives hold them (push-pull mm, rotation deg); thread-safe.
  using DrivePositions = std::function<AxisPositions()>;
  /// Real time only (the steady clock): during run() the world runs on a thread of its own,
  /// its physics reading the wire's positions from `drives`, and run()'s thread only takes the
  /// world's newest inputs, steps the loop (every period, and at once on a frame) and judges.
  /// Without it the world is stepped in run()'s thread before each period, its physics reading
  /// the axes' reported state: deterministic on a simulated clock.
  void runWorldOnItsOwnThread(DrivePositions drives) { drive_positions_ = std::move(drives); }
  /// Extra sink for the inputs (frames, master commands, force readings, tip truth) so that
  /// the LCM log holds the whole run.
  void setInputLogger(std::function<void(const endoservo_lcm::frame_t*, const endoservo_lcm::master_command_t*,
                                         const endoservo_lcm::force_reading_t*, const endoservo_lcm::tip_truth_t*)> f) {
    input_logger_ = std::move(f);
  }

  /// Runs to the end (arrival + settle, the script's end, or duration), one control period
  /// after the other on the clock; `stop_flag` ends it early.
  RunResult run(const std::atomic<bool>* stop_flag = nullptr);

  /// Where the operator's tracker init goes besides the loop (the LCM log).
  void setInitLogger(std::function<void(const endoservo_lcm::tracker_init_t&)> f) { init_logger_ = std::move(f); }
  /// Where the roadmap (acquired at the start) and the operator's target go besides the loop.
  void setRoadmapLogger(std::function<void(const endoservo_lcm::roadmap_t&)> f) { roadmap_logger_ = std::move(f); }
  void setTargetLogger(std::function<void(const endoservo_lcm::target_t&)> f) { target_logger_ = std::move(f); }

  control::ControlLoop& loop() { return *loop_; }
  sim::Simulator& simulator() { return *sim_; }
  /// The phantom's true route to the target (it only judges: the terminal plans its own).
  const servo::Route& route() const { return route_; }
  const RunSettings& settings() const { return settings_; }
  /// Loop time of the run's start (microseconds) and the current loop time.
  int64_t startUtime() const { return start_utime_; }
  int64_t nowUtime() const { return now_utime_; }
  /// Wall-clock utime for message stamps: the clock's wall time at the start plus the elapsed
  /// loop time, so that the stamps' differences are the loop's own periods (a replay of the
  /// log then steps the loop with exactly the periods it had).
  int64_t wallUtime() const { return wallAt(now_utime_); }
  /// The wall-clock stamp of loop time `utime`.
  int64_t wallAt(int64_t utime) const { return wall_start_utime_ + (utime - start_utime_); }
  core::Clock& clock() { return clock_; }
  /// Every control period's start minus its deadline, us, from the run's start (bring-up and
  /// arming included); the periods in auto are RunResult's loop_max_late_ms.
  const control::LatencyHistogram& periodLateness() const { return period_lateness_us_; }
  /// The frame the loop had last, and its truth.
  const cv::Mat& lastFrame() const { return frames_.readSlot().image; }
  const sim::RenderTruth& lastTruth() const { return frames_.readSlot().truth; }
  /// The true target where it is in the world's current frame (it moves with breathing); the
  /// world's thread's, while it has one.
  servo::PointPx targetPx() const;
  const cv::Mat& roadmapImage() const { return roadmap_; }

 private:
  /// The period's switches (RunContext) as the world takes them.
  struct WorldControls {
    bool deliver_frames = true, deliver_force = true, deliver_master = true;
    std::optional<endoservo_lcm::master_command_t> master_override;
  };
  /// A frame as the world hands it to the terminal's side.
  struct FrameInput {
    cv::Mat image;
    sim::RenderTruth truth;
    int64_t sequence = 0;
    int64_t stamp_utime = 0;    ///< wall clock, as the frame message carries it
    int64_t arrival_utime = 0;  ///< loop time it was handed over
    servo::PointPx target_px = servo::PointPx::Zero();  ///< the true target in this frame
  };
  template <typename T>
  struct Arrived {
    T value{};
    int64_t arrival_utime = 0;  ///< loop time
    int64_t delivered = 0;      ///< messages delivered so far, this one included
  };
  /// What the run has seen so far, for its end and its result.
  struct Progress {
    double end_s = 0.0;
    double auto_since_s = -1.0, arrived_at_s = -1.0, stopped_since_s = -1.0;
    size_t events_seen = 0;
  };

  void buildRoute(double tolerance_px);
  void acquireRoadmap();
  void startWithMarkedTip();
  void sendTarget();
  void judgeRoute(RunResult& result) const;
  void finish(RunResult& result);
  // The terminal's side (run()'s thread).
  void runStepped(RunResult& result);
  void runThreaded(RunResult& result);
  bool period(const control::PeriodicRunner::Tick& tick, RunResult& result);
  void operatorResume(RunContext& ctx);
  void publishControls(const RunContext& ctx);
  void takeInputs();
  void deliverFrame(const FrameInput& f);
  void recordPeriod(const control::PeriodicRunner::Tick& tick, int64_t physics_done_utime,
                    int64_t events_done_utime, RunResult& result) const;
  bool watchEvents(double t_s, RunResult& result);
  // The world's side (its own thread, or run()'s before each period).
  WorldScheduler::Tasks worldTasks();
  void worldThread(std::atomic<bool>& done);
  void takeControls();
  AxisPositions reportedPositions(int64_t utime) const;
  void renderFrame(int64_t now_utime);
  void sendMaster(int64_t now_utime);
  void sendForce(int64_t now_utime);

  RunSettings settings_;
  sim::MasterScript script_;
  axes::SlaveAxes& axes_;
  core::Clock& clock_;
  control::OutputSink& sink_;
  std::unique_ptr<sim::Simulator> sim_;
  std::unique_ptr<control::ControlLoop> loop_;
  servo::Route route_;
  Hook hook_;
  FrameHook frame_hook_;
  std::function<void(const cv::Mat&)> frame_observer_;
  DrivePositions drive_positions_;
  std::function<void(const endoservo_lcm::frame_t*, const endoservo_lcm::master_command_t*,
                     const endoservo_lcm::force_reading_t*, const endoservo_lcm::tip_truth_t*)>
      input_logger_;
  std::function<void(const endoservo_lcm::tracker_init_t&)> init_logger_;
  std::function<void(const endoservo_lcm::roadmap_t&)> roadmap_logger_;
  std::function<void(const endoservo_lcm::target_t&)> target_logger_;
  int64_t start_utime_ = 0;
  int64_t wall_start_utime_ = 0;
  sim::Vec2 target_mm_ = sim::Vec2::Zero();  ///< the true target in the phantom's plane
  cv::Mat roadmap_;
  double roadmap_time_s_ = 0.0;              ///< simulated time of the roadmap
  servo::PointPx roadmap_target_px_ = servo::PointPx::Zero();  ///< the true target in the roadmap

  // Hand-offs between the world and the terminal's side.
  control::LatestSlot<FrameInput> frames_;
  control::LatestSlot<Arrived<endoservo_lcm::master_command_t>> masters_;
  int64_t masters_delivered_ = 0;  ///< the world's count (Arrived::delivered)
  int64_t masters_taken_ = 0;      ///< the terminal side's: the count at the last take
  control::LatestSlot<Arrived<endoservo_lcm::force_reading_t>> forces_;
  control::LatestSlot<WorldControls> controls_;
  control::Wakeup frame_wake_;  ///< a frame for the terminal's side (world thread only)

  // The terminal's side.
  const std::atomic<bool>* stop_flag_ = nullptr;
  std::unique_ptr<WorldScheduler> world_;
  int64_t now_utime_ = 0;
  axes::SlaveState axes_state_;  ///< the axes' reported state this period (stepped world)
  Progress progress_;
  control::LatencyHistogram period_lateness_us_{control::PeriodicRunner::kLatenessBucketUs,
                                                control::PeriodicRunner::kMaxLatenessUs};
  int resumes_done_ = 0;
  double release_until_s_ = -1.0;
  double motion_max_error_px_ = -1.0;

  // The world's side.
  WorldControls world_controls_;
  sim::RenderTruth world_truth_;  ///< of the frame rendered last
  int64_t frame_count_ = 0;
  int64_t master_sequence_ = 0;
  int64_t force_sequence_ = 0;
  int last_segment_ = -2;
  double max_force_n_ = 0.0;
  std::string world_error_;
  std::atomic<bool> world_failed_{false};
};

/// Text summary of a run (one line per item), as the main job prints it.
std::string summarize(const RunResult& r);

}  // namespace endoservo::harness
