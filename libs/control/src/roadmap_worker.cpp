#include "endoservo/control/roadmap_worker.hpp"

#include "endoservo/core/clock.hpp"
#include "endoservo/core/log.hpp"

namespace endoservo::control {

namespace {
/// The worker looks for a stop at least this often while nothing is asked of it, us.
constexpr int64_t kStopPollUs = 50'000;
}  // namespace

RoadmapAnalysis analyseRoadmap(const RoadmapConfig& config, const cv::Mat& image, int64_t utime,
                               double pixel_spacing_mm) {
  RoadmapAnalysis a;
  a.utime = utime;
  a.pixel_spacing_mm = pixel_spacing_mm;
  const roadmap::PlannerParams planner = config.planner.scaledFor(pixel_spacing_mm);
  auto map = std::make_shared<roadmap::VesselMap>(roadmap::VesselMap::analyse(image, planner));
  a.motion = std::make_unique<roadmap::MotionEstimator>(
      config.motion.scaledBy(config.planner.reference_pixel_spacing_mm / pixel_spacing_mm));
  a.motion->setRoadmap(image, map->mask());
  spdlog::info("roadmap at utime {}: {}x{} px, {} centreline pieces, {} junction(s), {} end(s), analysed in {:.0f} ms",
               utime, image.cols, image.rows, map->graph().edges.size(), map->graph().junctions(),
               map->graph().ends(), map->analyseMs());
  a.map = std::move(map);
  return a;
}

RoadmapWorker::RoadmapWorker(const RoadmapConfig& config, Analyser analyser) : analyser_(std::move(analyser)) {
  config.planner.validate();
  config.motion.validate();
  if (!analyser_) {
    analyser_ = [config](const cv::Mat& image, int64_t utime, double spacing) {
      return analyseRoadmap(config, image, utime, spacing);
    };
  }
  thread_ = std::thread([this] { run(); });
}

RoadmapWorker::~RoadmapWorker() {
  stop_ = true;
  wake_.post();
  thread_.join();
  delete ready_.exchange(nullptr);
  delete retired_.exchange(nullptr);
  delete plan_request_.exchange(nullptr);
  delete plan_done_.exchange(nullptr);
}

void RoadmapWorker::submitPlan(PlanRequest request) {
  delete plan_request_.exchange(new PlanRequest(std::move(request)), std::memory_order_acq_rel);
  wake_.post();
}

void RoadmapWorker::planIfAsked() {
  std::unique_ptr<PlanRequest> request(plan_request_.exchange(nullptr, std::memory_order_acq_rel));
  if (!request) return;
  auto done = std::make_unique<PlanDone>();
  done->outcome = planRoute(*request);
  done->request = std::move(*request);
  delete plan_done_.exchange(done.release(), std::memory_order_acq_rel);  // an untaken older one goes
}

void RoadmapWorker::retire(RoadmapAnalysis&& old) {
  if (!old.map && !old.motion) return;
  // One retired at a time; an older one the worker has not freed yet (two roadmaps adopted
  // before it ran) is freed here, which is rare.
  delete retired_.exchange(new RoadmapAnalysis(std::move(old)), std::memory_order_acq_rel);
}

void RoadmapWorker::submit(const cv::Mat& image, int64_t utime, double pixel_spacing_mm) {
  Job job{image.clone(), utime, pixel_spacing_mm};
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (!job_) outstanding_.fetch_add(1, std::memory_order_acq_rel);  // a waiting one is replaced
    job_ = std::move(job);
  }
  wake_.post();
}

void RoadmapWorker::run() {
  while (!stop_.load(std::memory_order_acquire)) {
    wake_.waitUntil(core::monotonicUtime() + kStopPollUs);
    if (stop_.load(std::memory_order_acquire)) return;
    planIfAsked();
    std::optional<Job> job;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      job.swap(job_);
    }
    if (!job) continue;
    delete retired_.exchange(nullptr, std::memory_order_acq_rel);
    analyse(*job);
    outstanding_.fetch_sub(1, std::memory_order_acq_rel);
  }
}

void RoadmapWorker::analyse(const Job& job) {
  try {
    auto result = std::make_unique<RoadmapAnalysis>(analyser_(job.image, job.utime, job.pixel_spacing_mm));
    delete ready_.exchange(result.release(), std::memory_order_acq_rel);  // an untaken older one goes
    ++analysed_;
  } catch (const roadmap::RoadmapError& e) {
    ++rejected_;
    spdlog::error("roadmap at utime {} rejected: {}", job.utime, e.what());
  }
}

}  // namespace endoservo::control
