#include "sim_test_support.hpp"

namespace endoservo::sim::test {

core::ConfigDocument defaultSimConfig() {
  return core::ConfigDocument::load(core::defaultConfigPath("sim.yaml"));
}

VesselPhantom builtInPhantom(const std::string& file_name) {
  return VesselPhantom::load(VesselPhantom::resolvePath(file_name));
}

SimulatorParams quietParams(int width_px, int height_px, bool noise, bool breathing) {
  SimulatorParams p = SimulatorParams::fromConfig(defaultSimConfig());
  p.width_px = width_px;
  p.height_px = height_px;
  if (!noise) p.render.noise_sd_grey = 0.0;
  if (!breathing) {
    p.render.breathing_amplitude_mm = Vec2::Zero();
    p.render.breathing_scale = 0.0;
  }
  p.render.distractors.clear();
  return p;
}

double distanceToCentreline(const VesselPhantom& ph, const Vec2& p, double* radius_mm) {
  double best = 1e300;
  for (const auto& s : ph.segments()) {
    double d;
    s.centreline.project(p, &d);
    if (d < best) {
      best = d;
      if (radius_mm) *radius_mm = s.radius_mm;
    }
  }
  return best;
}

}  // namespace endoservo::sim::test
