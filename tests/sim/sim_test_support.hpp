#pragma once
// Shared set-up of the simulator tests: the project's default sim.yaml and phantoms.
#include <string>

#include "endoservo/core/config.hpp"
#include "endoservo/sim/phantom.hpp"
#include "endoservo/sim/simulator.hpp"

namespace endoservo::sim::test {

/// config/sim.yaml of the source tree.
core::ConfigDocument defaultSimConfig();
/// A phantom of config/phantoms/ by file name.
VesselPhantom builtInPhantom(const std::string& file_name);
/// The default parameters with `noise_sd`, breathing and distractors as given (tests that
/// look at pixels want a quiet, still image).
SimulatorParams quietParams(int width_px, int height_px, bool noise, bool breathing);
/// Distance from p to the nearest centreline of the phantom, and the radius there.
double distanceToCentreline(const VesselPhantom& ph, const Vec2& p, double* radius_mm);

}  // namespace endoservo::sim::test
