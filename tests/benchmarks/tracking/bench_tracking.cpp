// bench_tracking: tracking only (update() calls), ASMS against OpenCV's TrackerKCF and
// TrackerCSRT on the same generated frames in the same run, grey and colour, 640x480 and
// 1024x1024, a 40x40 target moving 3 px per frame on a noisy textured background.
//
// Frames are rendered before timing starts and looped (the path is periodic, so the loop has no
// jump). Unless told otherwise it runs 5 repetitions and reports their median; at the end it
// prints a table of the medians with the ratios ASMS / KCF and ASMS / CSRT, and ASMS at
// 1024x1024 over ASMS at 640x480 (near 1 when the cost does not grow with the image).
//
//   bench_tracking [--benchmark_repetitions=N] [--benchmark_filter=asms] ...
#include <benchmark/benchmark.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/imgproc.hpp>
#include <opencv2/tracking.hpp>

#include "endoservo/core/config.hpp"
#include "endoservo/evaluation/metrics.hpp"
#include "endoservo/evaluation/synthetic.hpp"
#include "endoservo/tracking/asms_tracker.hpp"
#include "endoservo/tracking/image_view.hpp"

namespace ev = endoservo::evaluation;
namespace tr = endoservo::tracking;

namespace {

// Frames per loop: enough for a varied path, few enough that 1024x1024 colour fits in memory.
constexpr int kLoopFrames = 48;
constexpr double kTargetSidePx = 40.0;
constexpr double kTargetSpeedPxFrame = 3.0;
constexpr int kDefaultRepetitions = 5;

struct Scene {
  std::vector<cv::Mat> frames;
  /// The same frames with 3 channels: OpenCV's KCF and CSRT fail on 1-channel frames (KCF:
  /// "Matrix operand is an empty matrix"), so they get grey frames as BGR copies, made before
  /// timing.
  std::vector<cv::Mat> frames_3ch;
  std::vector<tr::Box> truth;
};

const Scene& scene(int width, int height, bool colour) {
  static std::map<std::tuple<int, int, bool>, std::unique_ptr<Scene>> cache;
  auto& slot = cache[{width, height, colour}];
  if (!slot) {
    ev::SyntheticParams p;
    p.width_px = width;
    p.height_px = height;
    p.colour = colour;
    p.frame_count = kLoopFrames;
    p.period_frames = kLoopFrames;
    p.target_width_px = kTargetSidePx;
    p.target_height_px = kTargetSidePx;
    p.max_speed_px_frame = kTargetSpeedPxFrame;
    p.scale_amplitude = 0.0;  // a 40x40 target throughout: KCF does not follow scale
    const ev::SyntheticSequence seq(p);
    slot = std::make_unique<Scene>();
    slot->frames.resize(kLoopFrames);
    slot->frames_3ch.resize(kLoopFrames);
    for (int i = 0; i < kLoopFrames; ++i) {
      seq.render(i, slot->frames[i]);
      if (colour) {
        slot->frames_3ch[i] = slot->frames[i];  // shares the pixels
      } else {
        cv::cvtColor(slot->frames[i], slot->frames_3ch[i], cv::COLOR_GRAY2BGR);
      }
      slot->truth.push_back(seq.truthAt(i));
    }
  }
  return *slot;
}

tr::TrackerParams defaultParams() {
  const auto doc = endoservo::core::ConfigDocument::load(endoservo::core::defaultConfigPath("tracker.yaml"));
  return tr::TrackerParams::fromConfig(doc.section("tracker"));
}

cv::Rect toRect(const tr::Box& b) {
  return cv::Rect(static_cast<int>(std::lround(b.left())), static_cast<int>(std::lround(b.top())),
                  static_cast<int>(std::lround(b.width)), static_cast<int>(std::lround(b.height)));
}

tr::Box fromRect(const cv::Rect& r) { return tr::Box::fromCorner(r.x, r.y, r.width, r.height); }

// Mean centre error over the timed frames, as a counter: a fast tracker that lost the target
// would not be a fair comparison.
void reportError(benchmark::State& state, double error_sum, int64_t frames) {
  state.counters["centre_error_px"] = frames > 0 ? error_sum / static_cast<double>(frames) : 0.0;
}

void benchAsms(benchmark::State& state, int width, int height, bool colour) {
  const Scene& s = scene(width, height, colour);
  tr::AsmsTracker tracker(defaultParams());
  tracker.init(tr::viewOf(s.frames[0]), s.truth[0]);
  size_t i = 1;
  double error_sum = 0.0;
  for (auto _ : state) {
    const tr::TrackResult r = tracker.update(tr::viewOf(s.frames[i]));
    benchmark::DoNotOptimize(r);
    error_sum += ev::centreErrorPx(r.box, s.truth[i]);
    i = (i + 1) % s.frames.size();
  }
  reportError(state, error_sum, state.iterations());
}

template <typename Create>
void benchOpenCv(benchmark::State& state, int width, int height, bool colour, Create create) {
  const Scene& s = scene(width, height, colour);
  cv::Ptr<cv::Tracker> tracker = create();
  tracker->init(s.frames_3ch[0], toRect(s.truth[0]));
  size_t i = 1;
  double error_sum = 0.0;
  cv::Rect box;
  for (auto _ : state) {
    const bool found = tracker->update(s.frames_3ch[i], box);
    benchmark::DoNotOptimize(found);
    error_sum += ev::centreErrorPx(fromRect(box), s.truth[i]);
    i = (i + 1) % s.frames.size();
  }
  reportError(state, error_sum, state.iterations());
}

struct Config {
  const char* name;
  int width;
  int height;
  bool colour;
};
const Config kConfigs[] = {
    {"grey/640x480", 640, 480, false},
    {"colour/640x480", 640, 480, true},
    {"grey/1024x1024", 1024, 1024, false},
    {"colour/1024x1024", 1024, 1024, true},
};
const char* const kTrackers[] = {"asms", "kcf", "csrt"};

// Console output as usual, and the median (or, without repetitions, the single) real time of
// every benchmark kept for the summary table.
class CollectingReporter : public benchmark::ConsoleReporter {
 public:
  explicit CollectingReporter(OutputOptions options) : ConsoleReporter(options) {}
  void ReportRuns(const std::vector<Run>& runs) override {
    ConsoleReporter::ReportRuns(runs);
    for (const auto& run : runs) {
      const std::string name = run.run_name.function_name;  // the registered name, no suffixes
      const Times t{run.GetAdjustedRealTime(), run.GetAdjustedCPUTime()};
      if (run.run_type == Run::RT_Aggregate && run.aggregate_name == "median") {
        median_ms_[name] = t;
      } else if (run.run_type == Run::RT_Iteration && median_ms_.count(name) == 0) {
        single_ms_[name] = t;
      }
    }
  }
  /// Real (cpu = false) or CPU time in ms; NaN when the benchmark did not run (filtered out).
  double ms(const std::string& name, bool cpu) const {
    if (auto it = median_ms_.find(name); it != median_ms_.end()) return cpu ? it->second.cpu : it->second.real;
    if (auto it = single_ms_.find(name); it != single_ms_.end()) return cpu ? it->second.cpu : it->second.real;
    return std::nan("");
  }
  bool hasMedians() const { return !median_ms_.empty(); }

 private:
  struct Times {
    double real;
    double cpu;
  };
  std::map<std::string, Times> median_ms_;
  std::map<std::string, Times> single_ms_;
};

void printSummary(const CollectingReporter& r) {
  // Real time is what a frame costs the servo loop; CPU time is steadier on a loaded machine
  // (ASMS is single-threaded; OpenCV's trackers may use both cores, so their CPU time can
  // exceed their real time).
  for (bool cpu : {false, true}) {
    std::printf("\nTracking only, %s %s time per frame (ms), %dx%d px target:\n",
                r.hasMedians() ? "median" : "single-run", cpu ? "CPU" : "real",
                static_cast<int>(kTargetSidePx), static_cast<int>(kTargetSidePx));
    std::printf("%-18s %10s %10s %10s %10s %11s\n", "frames", "asms", "kcf", "csrt", "asms/kcf",
                "asms/csrt");
    for (const auto& c : kConfigs) {
      const double asms = r.ms(std::string("asms/") + c.name, cpu);
      const double kcf = r.ms(std::string("kcf/") + c.name, cpu);
      const double csrt = r.ms(std::string("csrt/") + c.name, cpu);
      std::printf("%-18s %10.4f %10.4f %10.4f %10.4f %11.5f\n", c.name, asms, kcf, csrt,
                  asms / kcf, asms / csrt);
    }
    for (const char* mode : {"grey", "colour"}) {
      const double small = r.ms(std::string("asms/") + mode + "/640x480", cpu);
      const double large = r.ms(std::string("asms/") + mode + "/1024x1024", cpu);
      std::printf("asms %s 1024x1024 / 640x480 = %.3f (image area ratio %.2f)\n", mode,
                  large / small, 1024.0 * 1024.0 / (640.0 * 480.0));
    }
  }
}

bool hasFlag(int argc, char** argv, const std::string& flag) {
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]).rfind(flag, 0) == 0) return true;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  for (const auto& c : kConfigs) {
    for (const char* t : kTrackers) {
      const std::string name = std::string(t) + "/" + c.name;
      benchmark::internal::Benchmark* b = nullptr;
      if (std::string(t) == "asms") {
        b = benchmark::RegisterBenchmark(name.c_str(), benchAsms, c.width, c.height, c.colour);
      } else if (std::string(t) == "kcf") {
        b = benchmark::RegisterBenchmark(name.c_str(), [c](benchmark::State& s) {
          benchOpenCv(s, c.width, c.height, c.colour, [] { return cv::TrackerKCF::create(); });
        });
      } else {
        b = benchmark::RegisterBenchmark(name.c_str(), [c](benchmark::State& s) {
          benchOpenCv(s, c.width, c.height, c.colour, [] { return cv::TrackerCSRT::create(); });
        });
      }
      b->Unit(benchmark::kMillisecond)->UseRealTime();
    }
  }
  // Medians by default: add repetitions unless the command line sets them.
  std::vector<std::string> args(argv, argv + argc);
  if (!hasFlag(argc, argv, "--benchmark_repetitions")) {
    args.push_back("--benchmark_repetitions=" + std::to_string(kDefaultRepetitions));
    if (!hasFlag(argc, argv, "--benchmark_report_aggregates_only")) {
      args.push_back("--benchmark_report_aggregates_only=true");
    }
  }
  std::vector<char*> cargs;
  for (auto& a : args) cargs.push_back(a.data());
  int cargc = static_cast<int>(cargs.size());
  benchmark::Initialize(&cargc, cargs.data());
  if (benchmark::ReportUnrecognizedArguments(cargc, cargs.data())) return 1;
  // Colours only on a terminal (a custom reporter does not follow --benchmark_color).
  const bool terminal = ::isatty(STDOUT_FILENO) == 1;
  CollectingReporter reporter(terminal ? benchmark::ConsoleReporter::OO_ColorTabular
                                       : benchmark::ConsoleReporter::OO_Tabular);
  benchmark::RunSpecifiedBenchmarks(&reporter);
  benchmark::Shutdown();
  printSummary(reporter);
  return 0;
}
