#pragma once
// The anatomy's motion against the roadmap (roadmap::MotionEstimator: breathing shifts and
// scales the live image) estimated off the control thread: about 2 ms per 1024x1024 frame,
// while a frame's control step is a few tenths of a millisecond without it. A worker at normal
// priority takes the newest frame, estimates, and hands the estimate back; the control thread
// uses the newest one (breathing moves a few px per second, so an estimate one frame old is
// as good). Each roadmap's estimator is numbered: an estimate made against an older roadmap
// is never taken for the newer one's.
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>
#include <thread>

#include <opencv2/core.hpp>

#include "endoservo/control/handoff.hpp"
#include "endoservo/roadmap/motion.hpp"

namespace endoservo::control {

/// Updates `estimator` on the live `frame`; a frame it cannot use keeps the last estimate (a
/// missed frame is harmless: breathing moves a few px per frame) and is logged, rate-limited.
/// False then. The loop's own estimate and the worker's both go through it.
bool updateMotionEstimate(roadmap::MotionEstimator& estimator, const cv::Mat& frame, int64_t now_utime);

class MotionWorker {
 public:
  struct Estimate {
    roadmap::Motion motion;
    uint64_t roadmap_number = 0;  ///< the estimator's (MotionWorker::adopt)
  };

  MotionWorker();
  /// Stops the thread.
  ~MotionWorker();
  MotionWorker(const MotionWorker&) = delete;
  MotionWorker& operator=(const MotionWorker&) = delete;

  /// The control thread: a new roadmap's estimator, numbered `roadmap_number` (lock-free: an
  /// atomic exchange); the worker frees the old one.
  void adopt(std::unique_ptr<roadmap::MotionEstimator> estimator, uint64_t roadmap_number);
  /// One thread (the LCM thread): a live frame, copied.
  void offerFrame(const cv::Mat& image);
  /// The control thread: the newest estimate since the last call, if any.
  std::optional<Estimate> takeEstimate();
  /// Frames estimated, and those whose estimate failed (the previous one kept).
  uint64_t estimated() const { return estimated_.load(); }
  uint64_t failed() const { return failed_.load(); }

 private:
  struct Adopted {
    std::unique_ptr<roadmap::MotionEstimator> estimator;
    uint64_t roadmap_number = 0;
  };
  void run();
  void estimate(const cv::Mat& frame);

  LatestSlot<cv::Mat> frames_;
  LatestSlot<Estimate> estimates_;
  std::atomic<Adopted*> adopted_{nullptr};
  Adopted current_;  ///< the worker's own
  Wakeup wake_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> estimated_{0}, failed_{0};
  std::thread thread_;
};

}  // namespace endoservo::control
