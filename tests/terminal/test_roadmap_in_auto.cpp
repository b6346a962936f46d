// A roadmap analysed off the loop's thread: a target that arrives meanwhile waits for it and is
// planned on it when it is ready, and a roadmap that arrives during the advance to a target is
// swapped in at a step while the loop goes on (the simulated world, in simulated time).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "endoservo/control/control_loop.hpp"
#include "endoservo/control/motion_worker.hpp"
#include "endoservo/control/replay_axes.hpp"
#include "endoservo/control/roadmap_worker.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/harness/closed_loop_run.hpp"
#include "endoservo/harness/main_job.hpp"
#include "endoservo/harness/virtual_slave.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "sim_test_support.hpp"

namespace endoservo::control {
namespace {

core::ConfigDocument shipped(const char* file) { return core::ConfigDocument::load(core::defaultConfigPath(file)); }

RoadmapConfig roadmapConfig(const core::ConfigDocument& servo_doc) {
  return RoadmapConfig::fromConfig(servo_doc.section("roadmap"), servo_doc.section("roadmap_motion"));
}

TEST(RoadmapWhileAnalysed, ATargetWaitsForTheRoadmapAndIsPlannedOnItWhenReady) {
  spdlog::set_level(spdlog::level::warn);
  const core::ConfigDocument servo_doc = shipped("servo.yaml");
  ReplayAxes axes;
  OutputSink sink;
  ControlLoop loop(LoopConfig::fromConfig(servo_doc.section("servo_app")),
                   supervisor::Limits::fromConfig(shipped("supervisor.yaml").section("supervisor")),
                   servo::ServoParams::fromConfig(servo_doc.section("servo")),
                   tracking::TrackerParams::fromConfig(shipped("tracker.yaml").section("tracker")), axes, sink,
                   [] { return int64_t{0}; });
  const RoadmapConfig config = roadmapConfig(servo_doc);
  loop.setRoadmapConfig(config);
  sim::Simulator sim(sim::test::builtInPhantom("paper_cerebral.yaml"), sim::test::quietParams(512, 512, false, false));
  cv::Mat roadmap_image, frame;
  sim.renderRoadmap(roadmap_image);
  const sim::RenderTruth truth = sim.render(frame);
  const sim::Route route = sim.phantom().route("task_a");
  const sim::Vec2 target_px = sim.mapping().toPx(route.centreline_mm.pointAt(route.centreline_mm.length() - 8.0));

  loop.setRoadmapBeingAnalysed(true);
  endoservo_lcm::target_t t{};
  t.action = endoservo_lcm::target_t::ACTION_SET;
  t.x_px = target_px.x();
  t.y_px = target_px.y();
  t.tolerance_px = 2.0;
  loop.onTarget(t);
  EXPECT_EQ(loop.routeStatus(), "roadmap being analysed, target planned when ready");
  EXPECT_FALSE(loop.servo().hasRoute());  // nothing to follow: nothing moves meanwhile

  // The analysis is swapped in; the tip is tracked; the target is planned once the analysis
  // is declared over, not on a half-adopted roadmap.
  loop.adoptRoadmap(analyseRoadmap(config, roadmap_image, 1, sim.mapping().mm_per_px));
  const cv::Rect2d b = truth.tip_box_px;
  loop.onTrackerInit(tracking::Box::fromCorner(b.x, b.y, b.width, b.height));
  loop.onFrame(tracking::viewOf(frame), 2, 0, 2);
  EXPECT_FALSE(loop.plannedRoute().has_value());
  loop.setRoadmapBeingAnalysed(false);
  ASSERT_TRUE(loop.plannedRoute().has_value()) << loop.lastPlanError();
  EXPECT_EQ(loop.routeStatus(), "route planned on the roadmap");
  EXPECT_TRUE(loop.servo().hasRoute());
  EXPECT_FALSE(loop.plannedRoute()->bifurcations.empty());
}

/// A loop on the paper's phantom at 512 px with its roadmap adopted and the tip tracked.
struct PlannedScene {
  core::ConfigDocument servo_doc = shipped("servo.yaml");
  ReplayAxes axes;
  OutputSink sink;
  ControlLoop loop{LoopConfig::fromConfig(servo_doc.section("servo_app")),
                   supervisor::Limits::fromConfig(shipped("supervisor.yaml").section("supervisor")),
                   servo::ServoParams::fromConfig(servo_doc.section("servo")),
                   tracking::TrackerParams::fromConfig(shipped("tracker.yaml").section("tracker")), axes, sink,
                   [] { return int64_t{0}; }};
  sim::Simulator sim{sim::test::builtInPhantom("paper_cerebral.yaml"), sim::test::quietParams(512, 512, false, false)};
  endoservo_lcm::target_t target{};

  PlannedScene() {
    const RoadmapConfig config = roadmapConfig(servo_doc);
    loop.setRoadmapConfig(config);
    cv::Mat roadmap_image, frame;
    sim.renderRoadmap(roadmap_image);
    const sim::RenderTruth truth = sim.render(frame);
    loop.adoptRoadmap(analyseRoadmap(config, roadmap_image, 1, sim.mapping().mm_per_px));
    const cv::Rect2d b = truth.tip_box_px;
    loop.onTrackerInit(tracking::Box::fromCorner(b.x, b.y, b.width, b.height));
    loop.onFrame(tracking::viewOf(frame), 2, 0, 2);
    const sim::Route route = sim.phantom().route("task_a");
    const sim::Vec2 p = sim.mapping().toPx(route.centreline_mm.pointAt(route.centreline_mm.length() - 8.0));
    target.action = endoservo_lcm::target_t::ACTION_SET;
    target.x_px = p.x();
    target.y_px = p.y();
    target.tolerance_px = 2.0;
  }
};

TEST(PlanOnTheWorker, ARouteIsPlannedElsewhereAndSetWhenItsOutcomeIsAdopted) {
  spdlog::set_level(spdlog::level::warn);
  PlannedScene scene;
  scene.loop.setPlanElsewhere(true);
  scene.loop.onTarget(scene.target);
  EXPECT_FALSE(scene.loop.servo().hasRoute());  // not planned on the loop's thread
  EXPECT_EQ(scene.loop.routeStatus(), "route being planned on the roadmap");
  std::optional<PlanRequest> request = scene.loop.takePlanRequest();
  ASSERT_TRUE(request);
  EXPECT_FALSE(scene.loop.takePlanRequest());  // handed over once
  RoadmapWorker worker(roadmapConfig(scene.servo_doc));
  worker.submitPlan(*request);
  std::unique_ptr<RoadmapWorker::PlanDone> done;
  for (int i = 0; i < 2000 && !done; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    done = worker.takePlan();
  }
  ASSERT_TRUE(done) << "the worker planned nothing within 10 s";
  ASSERT_TRUE(done->outcome.route) << done->outcome.error;
  scene.loop.adoptPlan(done->request, std::move(done->outcome));
  EXPECT_TRUE(scene.loop.servo().hasRoute());
  EXPECT_EQ(scene.loop.routeStatus(), "route planned on the roadmap");
  EXPECT_FALSE(scene.loop.plannedRoute()->bifurcations.empty());
}

TEST(PlanOnTheWorker, APlanOutdatedByANewerTargetOrAClearIsNotSet) {
  spdlog::set_level(spdlog::level::warn);
  PlannedScene scene;
  scene.loop.setPlanElsewhere(true);
  scene.loop.onTarget(scene.target);
  const std::optional<PlanRequest> first = scene.loop.takePlanRequest();
  ASSERT_TRUE(first);
  endoservo_lcm::target_t clear{};
  clear.action = endoservo_lcm::target_t::ACTION_CLEAR;
  scene.loop.onTarget(clear);
  scene.loop.adoptPlan(*first, planRoute(*first));
  EXPECT_FALSE(scene.loop.servo().hasRoute());  // the operator cleared it meanwhile
  scene.loop.onTarget(scene.target);
  const std::optional<PlanRequest> second = scene.loop.takePlanRequest();
  ASSERT_TRUE(second);
  scene.loop.adoptPlan(*first, planRoute(*first));  // late, of the cleared target
  EXPECT_FALSE(scene.loop.servo().hasRoute());
  scene.loop.adoptPlan(*second, planRoute(*second));
  EXPECT_TRUE(scene.loop.servo().hasRoute());
}

/// The scene's target planned on the loop's thread; whether the servo has its route.
bool planOnTheLoop(PlannedScene& scene) {
  spdlog::set_level(spdlog::level::warn);
  scene.loop.onTarget(scene.target);
  return scene.loop.servo().hasRoute();
}

/// The distance (px) from (x, y) to the nearest segment of `route`.
double distanceToRoute(const servo::Route& route, double x, double y) {
  double best = 1e300;
  const auto& pts = route.points();
  for (size_t i = 1; i < pts.size(); ++i) {
    const double ax = pts[i - 1].x(), ay = pts[i - 1].y();
    const double dx = pts[i].x() - ax, dy = pts[i].y() - ay;
    const double len2 = dx * dx + dy * dy;
    const double t = len2 > 0.0 ? std::clamp(((x - ax) * dx + (y - ay) * dy) / len2, 0.0, 1.0) : 0.0;
    best = std::min(best, std::hypot(x - ax - t * dx, y - ay - t * dy));
  }
  return best;
}

// The planned route is the tracker's prior in the loop: a marker-like blob far from the route
// (the box put on it by hand) is refused as off the route, the track is lost (the supervisor
// holds on it) and its text says why; without the route the same blob is tracked.
TEST(RoutePrior, ACandidateOffThePlannedRouteIsRefusedAndTheTrackSaysSo) {
  PlannedScene scene;
  ASSERT_TRUE(planOnTheLoop(scene)) << scene.loop.lastPlanError();
  cv::Mat frame;
  const sim::RenderTruth truth = scene.sim.render(frame);
  // A dark blob where no vessel of the route runs: the farthest of a few places from it.
  const double candidates[][2] = {{40, 40}, {470, 40}, {40, 470}, {470, 470}, {256, 40}, {256, 470}};
  double bx = 0, by = 0, far = -1;
  for (const auto& c : candidates) {
    const double d = distanceToRoute(scene.loop.servo().route(), c[0], c[1]);
    if (d > far) {
      far = d;
      bx = c[0];
      by = c[1];
    }
  }
  ASSERT_GT(far, 100.0) << "no place far from the route in the frame";
  cv::circle(frame, cv::Point(static_cast<int>(bx), static_cast<int>(by)), 4, cv::Scalar(20), cv::FILLED);
  const cv::Rect2d b = truth.tip_box_px;
  scene.loop.onTrackerInit(tracking::Box{bx, by, b.width, b.height});
  scene.loop.onFrame(tracking::viewOf(frame), 3, 1, 3);  // the tracker starts on the blob
  scene.loop.onFrame(tracking::viewOf(frame), 4, 2, 4);
  ASSERT_TRUE(scene.loop.lastTrack().has_value());
  EXPECT_EQ(scene.loop.lastTrack()->status, tracking::TrackStatus::kLost);
  EXPECT_STREQ(scene.loop.lastTrack()->status_text, "lost: the candidate was refused, off the planned route");
  scene.loop.onFrame(tracking::viewOf(frame), 5, 3, 5);  // the search after the loss refuses it too
  EXPECT_EQ(scene.loop.lastTrack()->status, tracking::TrackStatus::kLost);
  EXPECT_STREQ(scene.loop.lastTrack()->status_text, "lost: the candidate was refused, off the planned route");

  endoservo_lcm::target_t clear{};
  clear.action = endoservo_lcm::target_t::ACTION_CLEAR;
  scene.loop.onTarget(clear);
  scene.loop.onTrackerInit(tracking::Box{bx, by, b.width, b.height});
  scene.loop.onFrame(tracking::viewOf(frame), 6, 4, 6);
  scene.loop.onFrame(tracking::viewOf(frame), 7, 5, 7);
  EXPECT_EQ(scene.loop.lastTrack()->status, tracking::TrackStatus::kTracking) << scene.loop.lastTrack()->status_text;
  EXPECT_NEAR(scene.loop.lastTrack()->box.cx, bx, 2.0);
  EXPECT_NEAR(scene.loop.lastTrack()->box.cy, by, 2.0);
}

// On the true tip, the route planned from it does not refuse it.
TEST(RoutePrior, TheTipTheRouteWasPlannedFromIsTracked) {
  PlannedScene scene;
  ASSERT_TRUE(planOnTheLoop(scene)) << scene.loop.lastPlanError();
  cv::Mat frame;
  scene.sim.render(frame);
  scene.loop.onFrame(tracking::viewOf(frame), 3, 1, 3);
  ASSERT_TRUE(scene.loop.lastTrack().has_value());
  EXPECT_NE(scene.loop.lastTrack()->status, tracking::TrackStatus::kLost) << scene.loop.lastTrack()->status_text;
}

TEST(MotionOnTheWorker, ALiveFrameShiftedAgainstTheRoadmapIsEstimatedWithItsRoadmapsNumber) {
  spdlog::set_level(spdlog::level::warn);
  PlannedScene scene;
  const RoadmapConfig config = roadmapConfig(scene.servo_doc);
  cv::Mat roadmap_image, live;
  scene.sim.renderRoadmap(roadmap_image);
  RoadmapAnalysis analysis = analyseRoadmap(config, roadmap_image, 1, scene.sim.mapping().mm_per_px);
  MotionWorker worker;
  worker.adopt(std::move(analysis.motion), 7);
  // The roadmap itself moved by (6, -4) px: breathing's shift, as the estimator sees it.
  const cv::Mat shift = (cv::Mat_<double>(2, 3) << 1, 0, 6, 0, 1, -4);
  cv::warpAffine(roadmap_image, live, shift, roadmap_image.size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  std::optional<MotionWorker::Estimate> last;
  for (int i = 0; i < 400 && worker.estimated() < 3; ++i) {
    worker.offerFrame(live);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (auto e = worker.takeEstimate()) last = e;
  }
  if (auto e = worker.takeEstimate()) last = e;
  ASSERT_GE(worker.estimated(), 3u) << worker.failed() << " estimates failed";
  ASSERT_TRUE(last);
  EXPECT_EQ(last->roadmap_number, 7u);
  EXPECT_NEAR(std::abs(last->motion.t_px.x()), 6.0, 1.0);
  EXPECT_NEAR(std::abs(last->motion.t_px.y()), 4.0, 1.0);
}

struct NullSink : OutputSink {};

TEST(RoadmapInAuto, ARoadmapAnalysedOnTheWorkerIsSwappedInWhileTheAdvanceGoesOn) {
  spdlog::set_level(spdlog::level::warn);
  const core::ConfigDocument servo_doc = shipped("servo.yaml"), sim_doc = shipped("sim.yaml");
  const harness::RunSettings settings = harness::runSettingsFromConfig(sim_doc);
  core::SimulatedClock clock(core::monotonicUtime(), core::wallUtime());
  harness::VirtualSlave slave(axes::AxesConfig::fromConfig(shipped("axes.yaml")), clock);
  NullSink sink;
  harness::ClosedLoopRun run(sim_doc, servo_doc, shipped("supervisor.yaml"), shipped("tracker.yaml"), settings,
                             harness::mainJobScript(settings.duration_s), slave.axes(), slave.clock(), sink);
  const RoadmapConfig config = roadmapConfig(servo_doc);
  // The worker's analysis is held until the loop has run this many periods in auto beside it.
  constexpr int kPeriodsWhileAnalysing = 40;
  std::mutex m;
  std::condition_variable cv;
  bool release = false;
  RoadmapWorker worker(config, [&](const cv::Mat& image, int64_t utime, double spacing) {
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return release; });
    return analyseRoadmap(config, image, utime, spacing);
  });
  bool submitted = false, adopted = false;
  int periods_analysing = 0, periods_not_in_auto = 0;
  const roadmap::VesselMap* first_map = nullptr;
  run.setHook([&](harness::RunContext& ctx) {
    ControlLoop& loop = run.loop();
    if (!submitted && loop.state() == supervisor::State::kAuto && ctx.t_s > 3.0) {
      first_map = loop.vesselMap();
      worker.submit(run.roadmapImage(), run.wallUtime(), run.simulator().mapping().mm_per_px);
      submitted = true;
    }
    if (!submitted || adopted) return;
    if (periods_analysing < kPeriodsWhileAnalysing) {
      ASSERT_TRUE(worker.busy());
      loop.setRoadmapBeingAnalysed(true);
      if (loop.state() != supervisor::State::kAuto) ++periods_not_in_auto;
      if (++periods_analysing == kPeriodsWhileAnalysing) {
        std::lock_guard<std::mutex> lock(m);
        release = true;
        cv.notify_all();
      }
      return;
    }
    // In simulated time the step waits for the result, so the run stays repeatable.
    const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(60);
    while (worker.busy() && std::chrono::steady_clock::now() < give_up)
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    auto result = worker.takeResult();
    ASSERT_TRUE(result);
    worker.retire(loop.adoptRoadmap(std::move(*result)));
    loop.setRoadmapBeingAnalysed(false);
    adopted = true;
  });
  const harness::RunResult result = run.run();
  EXPECT_TRUE(submitted);
  EXPECT_TRUE(adopted);
  EXPECT_EQ(periods_analysing, kPeriodsWhileAnalysing);
  EXPECT_EQ(periods_not_in_auto, 0);
  EXPECT_NE(run.loop().vesselMap(), first_map);  // the new roadmap is the loop's
  EXPECT_TRUE(result.arrived);
  EXPECT_TRUE(result.stops.empty());
}

}  // namespace
TEST(PlanOnTheLoop, ARejectedTargetIsSaidAtOnceAndANewTargetClearsIt) {
  spdlog::set_level(spdlog::level::off);
  PlannedScene scene;
  EXPECT_FALSE(scene.loop.targetRejected());
  endoservo_lcm::target_t outside = scene.target;
  outside.x_px = 3.0;  // the image's corner: no vessel there
  outside.y_px = 3.0;
  scene.loop.onTarget(outside);
  EXPECT_TRUE(scene.loop.targetRejected());
  EXPECT_EQ(scene.loop.routeStatus().rfind("target rejected: ", 0), 0u) << scene.loop.routeStatus();
  EXPECT_NE(scene.loop.routeStatus().find("not in a vessel"), std::string::npos) << scene.loop.routeStatus();
  EXPECT_FALSE(scene.loop.servo().hasRoute());
  scene.loop.onTarget(scene.target);
  EXPECT_FALSE(scene.loop.targetRejected()) << scene.loop.routeStatus();
  EXPECT_TRUE(scene.loop.servo().hasRoute());
}

}  // namespace endoservo::control
