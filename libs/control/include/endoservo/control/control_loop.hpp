#pragma once
// The servo app's control loop, one object so that the app, the end-to-end tests and the
// benchmark run exactly the same code: frames -> tracker -> servo -> supervisor -> axes.
//
// Time is the caller's (a monotonic microsecond clock, real or simulated): every input is
// handed in with the time it arrived, and step(now) runs one control period. Outputs go to an
// OutputSink as the project's LCM messages (the app publishes them; tests inspect them).
// A period runs the stages of loop_stages.hpp: input snapshot -> servo -> supervisor -> axes ->
// publish (the track stage runs as frames arrive).
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "endoservo/axes/slave_axes.hpp"
#include "endoservo/control/link_monitor.hpp"
#include "endoservo/control/loop_stages.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/length_config.hpp"
#include "endoservo/lcm_types.hpp"
#include "endoservo/roadmap/motion.hpp"
#include "endoservo/roadmap/planner.hpp"
#include "endoservo/roadmap/side_pouch.hpp"
#include "endoservo/servo/route_guidance.hpp"
#include "endoservo/servo/tip_servo.hpp"
#include "endoservo/supervisor/supervisor.hpp"
#include "endoservo/tracking/asms_tracker.hpp"

namespace endoservo::control {

/// Settings of the loop (section `servo_app` of config/servo.yaml).
struct LoopConfig {
  // No in-code defaults: section servo_app of config/servo.yaml is the one truth (fromConfig).
  int64_t control_period_us;
  /// Arrival tolerance of a target sent without one: target_tolerance_px, or
  /// target_tolerance_mm converted with the roadmap's pixel spacing (targetTolerancePx()).
  core::PxOrMm target_tolerance;
  // Force feedback for the master's MR brake.
  double feedback_min_level;
  double feedback_max_level;
  double feedback_force_at_max_n;
  int status_every_periods;  ///< servo_status this often (and on every transition)
  int64_t link_loss_window_us;  ///< master commands lost on the link count this long (LinkMonitor)
  // Haptic guidance in teleop (servo_app.guidance) and the aneurysm necks it looks for on the
  // roadmap (servo_app.guidance.neck).
  servo::GuidanceParams guidance;
  roadmap::PouchParams guidance_neck;

  static LoopConfig fromConfig(const core::ConfigNode& section);
};

/// Route planning on the roadmap and the anatomy's motion (sections `roadmap` and
/// `roadmap_motion` of config/servo.yaml).
struct RoadmapConfig {
  roadmap::PlannerParams planner;
  roadmap::MotionParams motion;
  static RoadmapConfig fromConfig(const core::ConfigNode& roadmap_section,
                                  const core::ConfigNode& motion_section);
};

struct RoadmapAnalysis;  // roadmap_worker.hpp

/// A route to plan on a roadmap, from the tracked tip to a target (both in roadmap px): made on
/// the loop's thread, planned there (planRoute) or on a worker (ControlLoop::setPlanElsewhere).
struct PlanRequest {
  std::shared_ptr<const roadmap::VesselMap> map;  ///< the roadmap it is planned on
  roadmap::PointPx tip_px, target_px;
  std::vector<roadmap::PointPx> hints_px;
  double tolerance_px = 0.0;
  endoservo_lcm::target_t target{};  ///< the operator's target, as it came
  uint64_t generation = 0;  ///< the loop's count of targets when it was made: a later target outdates it
};

/// A route planned, or why it could not be.
struct PlanOutcome {
  std::optional<roadmap::PlannedRoute> route;
  std::string error;  ///< roadmap::RoadmapError's text when there is no route
};

/// Plans `request` on its map. Thread-safe: it reads only its argument.
PlanOutcome planRoute(const PlanRequest& request);

/// The polyline the tracker's route prior is given for `route`: its centreline, with every
/// bifurcation's branches not taken inserted as out-and-back detours at the route point
/// nearest their junction (the prior then admits a tip in their first few vessel widths).
std::vector<tracking::PointPx> withOtherBranches(const servo::Route& route);

/// Where the loop's messages go.
class OutputSink {
 public:
  virtual ~OutputSink() = default;
  virtual void tipTrack(const endoservo_lcm::tip_track_t&) {}
  virtual void axisCommand(const endoservo_lcm::axis_command_t&) {}
  virtual void axisState(const endoservo_lcm::axis_state_t&) {}
  virtual void servoStatus(const endoservo_lcm::servo_status_t&) {}
  virtual void forceFeedback(const endoservo_lcm::force_feedback_t&) {}
};

/// One control period, for plots and summaries.
struct Sample {
  int64_t utime = 0;
  supervisor::State state = supervisor::State::kIdle;
  double target_error_px = -1.0;  ///< tracked tip to target, -1 without a target or tip
  double force_n = 0.0;
  double push_mm_s = 0.0;         ///< commanded (after the supervisor)
  double rotation_deg_s = 0.0;
  double push_position_mm = 0.0;
  double rotation_position_deg = 0.0;
};

/// What stopped or changed the loop, in order.
struct Event {
  int64_t utime = 0;
  supervisor::Transition transition;
};

class ControlLoop {
 public:
  /// `wall_clock` stamps outgoing messages (utime, microseconds since the epoch); the loop's
  /// own time (ages, periods) is the `now_utime` its methods are given.
  ControlLoop(const LoopConfig& config, const supervisor::Limits& limits,
              const servo::ServoParams& servo_params, const tracking::TrackerParams& tracker_params,
              axes::SlaveAxes& axes, OutputSink& sink, std::function<int64_t()> wall_clock);
  // The servo stage holds a call back into this object.
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  // ---- inputs ----
  /// A frame arrived at loop time `now_utime`: tracks it (if the tracker is initialised or an
  /// init is pending) and publishes the tip track.
  void onFrame(const tracking::ImageView& frame, int64_t frame_utime, int64_t sequence,
               int64_t now_utime);
  /// A master command arrived at loop time `now_utime` and wall time `arrival_wall_utime` (the
  /// terminal's clock, against which m.utime, the master's stamp, gives the link's one-way
  /// delay). A command older than the latest (reordered on the link) is dropped. A replay,
  /// which has no arrival times, hands in the command's own stamp: no delay. `arrived`: the
  /// commands that came since the previous call, this one included, when only the latest of
  /// them is handed in (the terminal's hand-off): those passed over are not lost.
  void onMasterCommand(const endoservo_lcm::master_command_t& m, int64_t now_utime,
                       int64_t arrival_wall_utime, int64_t arrived = 1);
  /// The master link's figures at loop time `now_utime`.
  LinkReport linkReport(int64_t now_utime) const { return link_.report(now_utime); }
  /// The loop time of the latest period's snapshot.
  int64_t lastSnapshotUtime() const { return inputs_.now_utime; }
  void onForce(const endoservo_lcm::force_reading_t& f, int64_t now_utime);
  /// A target (with waypoints) or a clear; an invalid one is rejected with a log line. With a
  /// roadmap the route is planned on it, from the tracked tip to the target (the waypoints
  /// are hints), as soon as the tip is tracked; a target the planner cannot reach leaves the
  /// servo without a route (nothing moves) and lastPlanError() says why. Without a roadmap
  /// the route runs straight through the waypoints to the target.
  void onTarget(const endoservo_lcm::target_t& t);
  /// Settings of the planner and the motion estimator; a roadmap before them is rejected.
  void setRoadmapConfig(const RoadmapConfig& config);
  /// A roadmap (a frame taken with contrast, `utime` its acquisition time): analysed now; the
  /// next target is planned on it, and the anatomy's motion is measured against it from the
  /// next live frame on. Returns false (logged, the previous roadmap kept) if it is unusable.
  /// `pixel_spacing_mm` (the roadmap's geometry) scales the planner's px settings.
  bool onRoadmap(const cv::Mat& image, int64_t utime, double pixel_spacing_mm);
  /// The image scale the operator calibrated in the live view (a known length clicked, for a
  /// camera whose frames say none): it replaces the roadmap's spacing for what the loop reports
  /// in mm. Ignored (logged) unless finite and > 0.
  void setCalibratedPixelSpacing(double mm_per_px);
  /// Size of a pixel in the vessels' plane, mm: the operator's calibration if there is one, else
  /// the adopted roadmap's; 0 when neither is known.
  double pixelSpacingMm() const { return calibrated_spacing_mm_ > 0 ? calibrated_spacing_mm_ : roadmap_spacing_mm_; }
  bool pixelSpacingCalibrated() const { return calibrated_spacing_mm_ > 0; }
  /// A route from a vessel map (centreline) to its last point.
  void setRoute(const servo::Route& route);
  /// (Re)initialises the tracker on the next frame with this box (or on `frame` now).
  void onTrackerInit(const tracking::Box& box);
  /// An e-stop from the terminal itself (the live view's e-stop key): the next step() sees
  /// the e-stop pressed, which latches e-stop in the supervisor until an operator reset.
  void requestEStop() { inputs_.estop_requested = true; }
  /// The latest force reading received (for the live view), if any.
  const std::optional<endoservo_lcm::force_reading_t>& lastForce() const { return inputs_.force; }
  const axes::SlaveState& lastSlaveState() const { return axes_stage_.slave(); }
  void initTracker(const tracking::ImageView& frame, const tracking::Box& box);

  /// Prepares the drives (SlaveAxes::bringUp: for CiA 402, NMT and SDO setup), waiting for
  /// them: call it once before the first period, after which the drives watch the loop's
  /// heartbeat. A failure is the axes' error: arming is then refused, saying why.
  void bringUpAxes() { axes_stage_.bringUp(); }
  /// One control period at loop time `now_utime`.
  void step(int64_t now_utime);
  /// Stops and disables the drives (SIGINT/SIGTERM, end of run); publishes the last status.
  void shutdown(int64_t now_utime);

  // ---- observation ----
  supervisor::State state() const { return supervisor_.state(); }
  const supervisor::Supervisor& supervisor() const { return supervisor_; }
  const servo::TipServo& servo() const { return servo_; }
  const servo::ServoOutput& lastServoOutput() const { return servo_stage_.last(); }
  const supervisor::Command& lastCommand() const { return command_; }
  std::optional<tracking::TrackResult> lastTrack() const { return inputs_.track; }
  const std::vector<Sample>& samples() const { return samples_; }
  const std::vector<Event>& events() const { return events_; }
  void keepSamples(bool keep) { keep_samples_ = keep; }
  const LoopConfig& config() const { return config_; }
  /// The configured target tolerance in px: in mm, at pixelSpacingMm() (the live view's
  /// calibration, else the adopted roadmap's spacing). Throws core::ConfigError naming
  /// servo_app.target_tolerance_mm when neither is known.
  double targetTolerancePx() const { return config_.target_tolerance.px(pixelSpacingMm()); }
  bool hasRoadmap() const { return vessel_map_ != nullptr; }
  const roadmap::VesselMap* vesselMap() const { return vessel_map_.get(); }
  /// The last route planned on the roadmap (roadmap px), if any.
  const std::optional<roadmap::PlannedRoute>& plannedRoute() const { return planned_; }
  /// The aneurysm necks found beside the last route planned on the roadmap.
  const std::vector<roadmap::SidePouch>& routeNecks() const { return necks_; }
  /// The haptic guidance's last output (computed every period; off unless configured).
  const servo::GuidanceOutput& lastGuidance() const { return guidance_out_; }
  const servo::RouteGuidance& guidance() const { return guidance_; }
  /// Why the last target could not be planned (empty when it could).
  const std::string& lastPlanError() const { return plan_error_; }
  /// The anatomy's motion from the roadmap to the latest live frame (identity without one).
  roadmap::Motion anatomyMotion() const;
  const roadmap::MotionEstimator* motionEstimator() const { return motion_.get(); }
  /// The servo's route as it lies in the latest live frame (moved with the anatomy): what the
  /// live view draws.
  servo::Route routeInLiveFrame() const;

 private:
  /// The input snapshot stage: the latest inputs and the axes' state; takes the e-stop request.
  InputSnapshot takeSnapshot(int64_t now_utime);
  /// The supervisor stage: steps it, logs and records transitions and refusals.
  supervisor::Command supervise(const supervisor::Inputs& in, int64_t now_utime);
  /// The publish stage: axis command, axis state, status when due, the period's sample.
  void publish(int64_t now_utime, const axes::CommandResult& sent, bool tip_valid);
  void publishStatus(bool force);
  void planPendingTarget();
  /// The guidance stage: the period's guidance level from the tip and the operator's command.
  void updateGuidance(const InputSnapshot& snapshot, const servo::ServoInputs& si);
  /// No route to follow: the servo's and the guidance's cleared together.
  void dropRoute();
  /// The guidance follows the servo's route, with the route's hazards.
  void setGuidanceRoute(const std::vector<roadmap::SidePouch>& necks);
  void updateMotion(const tracking::ImageView& frame, int64_t now_utime);
  /// The planned route as the tracker's prior, in the live frame (moved with the anatomy); no
  /// prior without a route planned on the roadmap.
  void updateTrackerRoute();

  LoopConfig config_;
  supervisor::Supervisor supervisor_;
  servo::TipServo servo_;
  servo::RouteGuidance guidance_;
  servo::GuidanceOutput guidance_out_;
  std::vector<roadmap::SidePouch> necks_;
  tracking::AsmsTracker tracker_;
  ServoStage servo_stage_;
  AxesStage axes_stage_;
  OutputSink& sink_;
  std::function<int64_t()> wall_clock_;

  std::optional<tracking::Box> pending_init_;
  /// The latest inputs with their arrival times (on*() write them, the track on each frame);
  /// a period's snapshot is a copy taken at its start with the axes' state.
  InputSnapshot inputs_;
  LinkMonitor link_;
  /// The tip track sent for each frame, rewritten in place: its status text keeps its capacity.
  endoservo_lcm::tip_track_t track_message_{};

  supervisor::Command command_;
  int64_t sequence_ = 0;
  int64_t period_count_ = 0;
  supervisor::Transition last_transition_;
  bool keep_samples_ = true;
  bool shutting_down_ = false;
  std::vector<Sample> samples_;
  std::vector<Event> events_;

  // Route planning on the roadmap, and the anatomy's motion since it was taken.
  std::optional<RoadmapConfig> roadmap_config_;
  std::shared_ptr<const roadmap::VesselMap> vessel_map_;
  std::unique_ptr<roadmap::MotionEstimator> motion_;
  std::optional<endoservo_lcm::target_t> pending_target_;
  std::optional<roadmap::PlannedRoute> planned_;
  std::string plan_error_;
  double roadmap_spacing_mm_ = 0.0;     ///< the adopted roadmap's pixel spacing, mm (0: none)
  double calibrated_spacing_mm_ = 0.0;  ///< the live view's calibration, mm per px (0: none)
  bool route_in_roadmap_ = false;  ///< the servo's route is in roadmap px: the tip is mapped there
  /// The vessel's width the tracker's route prior allows, px (0: no prior): the widest lumen of
  /// the roadmap, and never less than twice the tip's distance from the route when it was planned.
  double route_prior_width_px_ = 0.0;

  // ---- a roadmap analysed on another thread (RoadmapWorker) ----
 public:
  /// Swaps `analysis` in whole (at the start of a step, on the loop's thread) and returns the
  /// previous roadmap's, for the caller to free off this thread. A target waiting for it is
  /// planned at the next tracked tip, as after onRoadmap().
  RoadmapAnalysis adoptRoadmap(RoadmapAnalysis&& analysis);
  /// Whether a roadmap is being analysed elsewhere: a target that arrives meanwhile waits for
  /// it (planned when it is ready); when the analysis ends without a roadmap (rejected), a
  /// waiting target is handled as it would have been without it.
  void setRoadmapBeingAnalysed(bool analysing);
  bool roadmapBeingAnalysed() const { return roadmap_being_analysed_; }
  /// What became of the last target, in words (for the status line, the view and the log).
  const std::string& routeStatus() const { return route_status_; }
  /// Whether the last target was rejected (its plan failed; routeStatus() says why).
  bool targetRejected() const;
  /// With true, a target is not planned on this thread: takePlanRequest() gives the request
  /// for a worker, and adoptPlan() takes its outcome (a plan takes milliseconds at 1024 px,
  /// more than a control period may spend).
  void setPlanElsewhere(bool elsewhere) { plan_elsewhere_ = elsewhere; }
  /// With true, the anatomy's motion is not estimated here (onFrame): a worker estimates it
  /// (MotionWorker) and setAnatomyMotion() hands each estimate in; adoptRoadmap() resets it.
  void setMotionElsewhere(bool elsewhere) { motion_elsewhere_ = elsewhere; }
  void setAnatomyMotion(const roadmap::Motion& motion) { external_motion_ = motion; }
  /// The plan waiting for a worker, if any (once).
  std::optional<PlanRequest> takePlanRequest();
  /// A worker's outcome of `request`: the route is set, or the target rejected. A roadmap
  /// adopted since the request makes the target wait for a plan on the new one instead.
  void adoptPlan(const PlanRequest& request, PlanOutcome outcome);

 private:
  PlanRequest makePlanRequest(const endoservo_lcm::target_t& t) const;
  void applyPlan(const PlanRequest& request, PlanOutcome outcome);

  bool roadmap_being_analysed_ = false;
  bool plan_elsewhere_ = false;
  bool motion_elsewhere_ = false;
  roadmap::Motion external_motion_;  ///< the worker's latest estimate, with motion_elsewhere_
  std::optional<PlanRequest> plan_request_;
  uint64_t target_generation_ = 0;  ///< targets (and clears) received: outdates plans still out
  std::string route_status_;
};

}  // namespace endoservo::control
