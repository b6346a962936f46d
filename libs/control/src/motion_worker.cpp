#include "endoservo/control/motion_worker.hpp"

#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"

namespace endoservo::control {
namespace {
/// The worker looks for a stop at least this often while no frame comes, us.
constexpr int64_t kStopPollUs = 50'000;
}  // namespace

MotionWorker::MotionWorker() : thread_([this] { run(); }) {}

MotionWorker::~MotionWorker() {
  stop_ = true;
  wake_.post();
  thread_.join();
  delete adopted_.exchange(nullptr);
}

void MotionWorker::adopt(std::unique_ptr<roadmap::MotionEstimator> estimator, uint64_t roadmap_number) {
  delete adopted_.exchange(new Adopted{std::move(estimator), roadmap_number}, std::memory_order_acq_rel);
  wake_.post();
}

void MotionWorker::offerFrame(const cv::Mat& image) {
  image.copyTo(frames_.writeSlot());
  frames_.publish();
  wake_.post();
}

std::optional<MotionWorker::Estimate> MotionWorker::takeEstimate() {
  if (!estimates_.take()) return std::nullopt;
  return estimates_.readSlot();
}

void MotionWorker::run() {
  while (!stop_.load(std::memory_order_relaxed)) {
    wake_.waitUntil(core::monotonicUtime() + kStopPollUs);
    if (std::unique_ptr<Adopted> next{adopted_.exchange(nullptr, std::memory_order_acq_rel)}) {
      current_ = std::move(*next);  // the old estimator is freed here, off the control thread
      Estimate& e = estimates_.writeSlot();
      e.motion = roadmap::Motion{};  // a new roadmap: no motion against it yet
      e.roadmap_number = current_.roadmap_number;
      estimates_.publish();
    }
    if (frames_.take() && current_.estimator) estimate(frames_.readSlot());
  }
}

bool updateMotionEstimate(roadmap::MotionEstimator& estimator, const cv::Mat& frame, int64_t now_utime) {
  std::string why;
  if (estimator.update(frame, &why)) return true;
  static core::RateLimitedCounter reports;
  if (uint64_t n = reports.countAndCheck(now_utime)) spdlog::warn("anatomy motion not updated: {} ({}x)", why, n);
  return false;
}

void MotionWorker::estimate(const cv::Mat& frame) {
  if (!updateMotionEstimate(*current_.estimator, frame, core::monotonicUtime())) {
    ++failed_;
    return;
  }
  ++estimated_;
  Estimate& e = estimates_.writeSlot();
  e.motion = current_.estimator->motion();
  e.roadmap_number = current_.roadmap_number;
  estimates_.publish();
}

}  // namespace endoservo::control
