#include "recorded_scene.hpp"

#include "endoservo/control/replay_axes.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/harness/closed_loop_run.hpp"

namespace endoservo::bench {
namespace {

struct NullSink : control::OutputSink {};

core::ConfigDocument shipped(const char* name) { return core::ConfigDocument::load(core::defaultConfigPath(name)); }

}  // namespace

RecordedScene renderRecordedScene(int frame_count) {
  core::ConfigDocument sim_doc = shipped("sim.yaml");
  sim_doc.applyOverride("sim.width_px=1024");
  sim_doc.applyOverride("sim.height_px=1024");
  NullSink null_sink;
  // The scene only renders the frames and gives the route: its axes never move.
  control::ReplayAxes unused;
  core::SimulatedClock scene_clock(0, core::wallUtime());
  harness::RunSettings settings;
  harness::ClosedLoopRun scene(sim_doc, shipped("servo.yaml"), shipped("supervisor.yaml"), shipped("tracker.yaml"),
                               settings,
                               sim::MasterScript::fromConfig(core::ConfigDocument::parse(
                                   "s:\n  segments:\n    - {duration_s: 1.0, push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}\n",
                                   "<bench scene>").section("s")),
                               unused, scene_clock, null_sink);
  sim::Simulator& sim = scene.simulator();
  RecordedScene out;
  // 10 mm into the trunk, the wire first left still there: a jump to it would blur the first
  // frame (motion blur follows the tip's speed), and a tracker initialised on a smeared tip
  // holds on the sharp frames after it.
  const double start_mm = 10.0;
  for (int i = 0; i < 10; ++i) sim.step(1.0 / 30.0, start_mm, 0.0);
  sim.renderRoadmap(out.roadmap);
  for (int i = 0; i < frame_count; ++i) {
    sim.step(1.0 / 30.0, start_mm + i * 0.1, 0.0);
    cv::Mat f;
    const sim::RenderTruth t = sim.render(f);
    if (i == 0) out.init_box = t.tip_box_px;
    out.frames.push_back(f.clone());
  }
  out.route = scene.route();
  out.target_px = scene.route().target();
  out.pixel_spacing_mm = sim.mapping().mm_per_px;
  return out;
}

}  // namespace endoservo::bench
