#pragma once
// The whole simulated slave side in one deterministic object: phantom, wire, load cell and
// renderer, stepped at dt from the two axis positions (push-pull mm, rotation deg). Where the
// positions come from (virtual CiA 402 drives on a CAN bus, see simulated_slave.hpp, or a test)
// is not its business; nothing here talks LCM or CAN.
#include <opencv2/core.hpp>

#include <cstdint>
#include <memory>
#include <string>

#include "endoservo/core/config.hpp"
#include "endoservo/sim/force_model.hpp"
#include "endoservo/sim/phantom.hpp"
#include "endoservo/sim/renderer.hpp"
#include "endoservo/sim/wire.hpp"

namespace endoservo::sim {

struct SimulatorParams {
  WireParams wire;
  ForceParams force;
  RenderParams render;
  int width_px = 1024;  // as config/sim.yaml (tests/config checks it)
  int height_px = 1024;
  uint64_t seed = 1;

  /// From a config document with sections `wire`, `force`, `render` and, in `sim`, the keys
  /// width_px, height_px and seed (the other keys of `sim` belong to the app).
  static SimulatorParams fromConfig(const core::ConfigDocument& doc);
};

struct SimState {
  double time_s = 0.0;
  double push_pull_mm = 0.0;     ///< axis position the state was computed from
  double rotation_deg = 0.0;     ///< axis position the state was computed from
  double insertion_velocity_mm_s = 0.0;
  WireState wire;
  ForceSample force;
};

class Simulator {
 public:
  Simulator(VesselPhantom phantom, const SimulatorParams& params);
  Simulator(const Simulator&) = delete;
  Simulator& operator=(const Simulator&) = delete;

  /// Advances time by dt_s (> 0) to the given axis positions.
  const SimState& step(double dt_s, double push_pull_mm, double rotation_deg);
  const SimState& state() const { return state_; }

  /// Renders the current state into `out` (see Renderer::render); the tip's image velocity
  /// over the last step gives the motion blur.
  RenderTruth render(cv::Mat& out);
  /// Renders the roadmap of the current state (Renderer::renderRoadmap): vessels filled with
  /// contrast, as an acquisition at the start of a procedure.
  RenderTruth renderRoadmap(cv::Mat& out);

  const VesselPhantom& phantom() const { return phantom_; }
  const Wire& wire() const { return *wire_; }
  const Renderer& renderer() const { return *renderer_; }
  const ImageMapping& mapping() const { return renderer_->mapping(); }
  /// The tip in the frame at the current time (breathing applied), px.
  Vec2 tipPx() const { return renderer_->toFramePx(state_.wire.tip_mm, state_.time_s); }

 private:
  VesselPhantom phantom_;
  std::unique_ptr<Wire> wire_;
  ForceModel force_;
  std::unique_ptr<Renderer> renderer_;
  SimState state_;
  Vec2 tip_velocity_px_s_ = Vec2::Zero();
};

}  // namespace endoservo::sim
