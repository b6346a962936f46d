// Benchmarks of the simulator (Google Benchmark; built, not run by ctest): a rendered frame at
// 640x480 and 1024x1024, fluoroscopy (with breathing, noise, distractors) and camera style,
// and one physics step (wire + force). Quote the medians:
//   bench_sim --benchmark_repetitions=10 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include "endoservo/core/config.hpp"
#include "endoservo/sim/simulator.hpp"

namespace {

using namespace endoservo;

std::unique_ptr<sim::Simulator> makeSim(int w, int h, bool camera) {
  const auto doc = core::ConfigDocument::load(core::defaultConfigPath("sim.yaml"));
  sim::SimulatorParams p = sim::SimulatorParams::fromConfig(doc);
  p.width_px = w;
  p.height_px = h;
  if (camera) p.render.style = sim::RenderStyle::kCamera;
  auto s = std::make_unique<sim::Simulator>(
      sim::VesselPhantom::load(sim::VesselPhantom::resolvePath("paper_cerebral.yaml")), p);
  // Wire 150 mm in (the longest part of a run), moving at the paper's 7.5 mm/s.
  for (double x = 0; x < 150.0; x += 0.25) s->step(1.0 / 30.0, x, 0.0);
  return s;
}

void BM_Render(benchmark::State& state) {
  auto s = makeSim(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)), state.range(2) != 0);
  cv::Mat frame;
  double x = 150.0;
  for (auto _ : state) {
    x += 0.25;
    s->step(1.0 / 30.0, x, 0.0);
    benchmark::DoNotOptimize(s->render(frame));
  }
  state.SetLabel(state.range(2) ? "camera" : "fluoroscopy");
}
BENCHMARK(BM_Render)->Args({640, 480, 0})->Args({1024, 1024, 0})->Args({1024, 1024, 1})->Unit(benchmark::kMillisecond);

void BM_PhysicsStep(benchmark::State& state) {
  auto s = makeSim(64, 48, false);
  double x = 150.0;
  for (auto _ : state) {
    x += 0.01;
    benchmark::DoNotOptimize(s->step(0.005, x, 0.0));
  }
}
BENCHMARK(BM_PhysicsStep)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
