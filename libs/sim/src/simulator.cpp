#include "endoservo/sim/simulator.hpp"

#include <cmath>

#include "endoservo/sim/error.hpp"

namespace endoservo::sim {
namespace {
// Image sizes the renderer accepts: a frame is at least a thumbnail and at most 8k square.
constexpr int kMinImagePx = 16;
constexpr int kMaxImagePx = 8192;
// Longest step the wire model is stepped with: a bigger dt is a caller's bug (the force
// velocity would be averaged over too long).
constexpr double kMaxStepS = 1.0;
}  // namespace

SimulatorParams SimulatorParams::fromConfig(const core::ConfigDocument& doc) {
  SimulatorParams p;
  p.wire = WireParams::fromConfig(doc.section("wire"));
  p.force = ForceParams::fromConfig(doc.section("force"));
  p.render = RenderParams::fromConfig(doc.section("render"));
  const auto sim = doc.section("sim");
  p.width_px = sim.getIntInRange("width_px", kMinImagePx, kMaxImagePx);
  p.height_px = sim.getIntInRange("height_px", kMinImagePx, kMaxImagePx);
  const long long seed = sim.get<long long>("seed");
  if (seed < 0) sim.fail("seed", "must be >= 0");
  p.seed = static_cast<uint64_t>(seed);
  return p;
}

Simulator::Simulator(VesselPhantom phantom, const SimulatorParams& params)
    : phantom_(std::move(phantom)),
      wire_(std::make_unique<Wire>(phantom_, params.wire, params.seed)),
      force_(params.force, params.seed + 1),
      renderer_(std::make_unique<Renderer>(phantom_, params.render, params.width_px, params.height_px,
                                           params.seed + 2)) {
  state_.wire = wire_->state();
  state_.force = force_.model(state_.wire, 0.0);
}

const SimState& Simulator::step(double dt_s, double push_pull_mm, double rotation_deg) {
  if (!(dt_s > 0.0) || dt_s > kMaxStepS)
    throw SimError("simulator: step dt " + std::to_string(dt_s) + " s is not in (0, 1] s");
  const double previous_inserted = state_.wire.inserted_mm;
  const Vec2 previous_tip_px = tipPx();
  state_.wire = wire_->update(push_pull_mm, rotation_deg);
  state_.time_s += dt_s;
  state_.push_pull_mm = push_pull_mm;
  state_.rotation_deg = rotation_deg;
  state_.insertion_velocity_mm_s = (state_.wire.inserted_mm - previous_inserted) / dt_s;
  state_.force = force_.sample(state_.wire, state_.insertion_velocity_mm_s);
  tip_velocity_px_s_ = (tipPx() - previous_tip_px) / dt_s;
  return state_;
}

RenderTruth Simulator::render(cv::Mat& out) {
  // The body every 2 px (its curvature is smooth at that scale; each drawn segment costs a
  // thick antialiased line), the J tip at its own finer sampling.
  const WireShape shape = wire_->shape(2.0 * renderer_->mapping().mm_per_px);
  return renderer_->render(shape, state_.time_s, tip_velocity_px_s_, out);
}

RenderTruth Simulator::renderRoadmap(cv::Mat& out) {
  const WireShape shape = wire_->shape(2.0 * renderer_->mapping().mm_per_px);
  return renderer_->renderRoadmap(shape, state_.time_s, out);
}

}  // namespace endoservo::sim
