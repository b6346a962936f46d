#pragma once
// The roadmap's analysis (vesselness, centreline graph, the motion estimator's reference) off
// the control thread: it takes 0.1 s for 1024x1024 on this machine and seconds in an emulated
// guest, while the drives stop after 150 ms without the loop's heartbeat. A worker at normal
// priority analyses each roadmap handed to it; the control thread takes the result, whole, at
// the start of a step (ControlLoop::adoptRoadmap). While one is being analysed, a target waits
// for it (ControlLoop::setRoadmapBeingAnalysed). The same worker plans the routes on the
// roadmap (ControlLoop::takePlanRequest / adoptPlan): milliseconds per target at 1024 px.
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include <opencv2/core.hpp>

#include "endoservo/control/control_loop.hpp"
#include "endoservo/control/handoff.hpp"

namespace endoservo::control {

/// A roadmap analysed, ready to be swapped into the loop.
struct RoadmapAnalysis {
  int64_t utime = 0;  ///< the roadmap's acquisition time
  double pixel_spacing_mm = 0.0;  ///< the roadmap's geometry: size of a pixel in the vessels' plane, mm
  std::shared_ptr<const roadmap::VesselMap> map;
  std::unique_ptr<roadmap::MotionEstimator> motion;
};

/// Analyses `image` (a frame taken with contrast, of geometry `pixel_spacing_mm`) with
/// `config`; throws roadmap::RoadmapError if it is unusable. Thread-safe: it reads only its
/// arguments.
RoadmapAnalysis analyseRoadmap(const RoadmapConfig& config, const cv::Mat& image, int64_t utime,
                               double pixel_spacing_mm);

class RoadmapWorker {
 public:
  using Analyser = std::function<RoadmapAnalysis(const cv::Mat& image, int64_t utime, double pixel_spacing_mm)>;

  /// Analyses with analyseRoadmap(config, ...), or with `analyser` when given (a test's).
  explicit RoadmapWorker(const RoadmapConfig& config, Analyser analyser = {});
  ~RoadmapWorker();
  RoadmapWorker(const RoadmapWorker&) = delete;
  RoadmapWorker& operator=(const RoadmapWorker&) = delete;

  /// Any thread: a roadmap to analyse (the image is copied). A roadmap still waiting for the
  /// worker is replaced: only the newest counts. busy() is true from here on.
  void submit(const cv::Mat& image, int64_t utime, double pixel_spacing_mm);
  /// A roadmap is submitted and not yet analysed (or its result not yet published). The result
  /// is published before this turns false, so a caller that reads busy() and then takeResult()
  /// never misses one.
  bool busy() const { return outstanding_.load(std::memory_order_acquire) > 0; }
  /// The control thread: the newest result, if one is ready (lock-free: an atomic exchange).
  std::unique_ptr<RoadmapAnalysis> takeResult() {
    return std::unique_ptr<RoadmapAnalysis>(ready_.exchange(nullptr, std::memory_order_acq_rel));
  }
  /// The control thread: a roadmap the loop no longer uses (ControlLoop::adoptRoadmap's
  /// return), freed by the worker at its next roadmap or at its end rather than on the control
  /// thread (a map is megabytes).
  void retire(RoadmapAnalysis&& old);
  /// The control thread: a route to plan (lock-free: an atomic exchange and a semaphore post;
  /// a request not yet taken is replaced).
  void submitPlan(PlanRequest request);
  /// A plan done, with its request.
  struct PlanDone {
    PlanRequest request;
    PlanOutcome outcome;
  };
  /// The control thread: the newest plan done, if one is ready (lock-free).
  std::unique_ptr<PlanDone> takePlan() {
    return std::unique_ptr<PlanDone>(plan_done_.exchange(nullptr, std::memory_order_acq_rel));
  }
  /// Roadmaps analysed so far and rejected so far.
  uint64_t analysed() const { return analysed_.load(); }
  uint64_t rejected() const { return rejected_.load(); }

 private:
  struct Job {
    cv::Mat image;
    int64_t utime = 0;
    double pixel_spacing_mm = 0.0;
  };
  void run();
  void analyse(const Job& job);
  void planIfAsked();

  Analyser analyser_;
  std::mutex mutex_;  ///< guards job_ (the submitter and the worker; never the control thread)
  Wakeup wake_;       ///< a roadmap or a plan to do, or the stop: posted without a lock
  std::optional<Job> job_;
  std::atomic<bool> stop_{false};
  std::atomic<int> outstanding_{0};
  std::atomic<RoadmapAnalysis*> ready_{nullptr};
  std::atomic<RoadmapAnalysis*> retired_{nullptr};
  std::atomic<PlanRequest*> plan_request_{nullptr};
  std::atomic<PlanDone*> plan_done_{nullptr};
  std::atomic<uint64_t> analysed_{0}, rejected_{0};
  std::thread thread_;
};

}  // namespace endoservo::control
