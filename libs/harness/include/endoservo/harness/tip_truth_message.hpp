#pragma once
// The simulator's ground truth as the LCM message tip_truth_t, for evaluation: one definition
// shared by endoservo-sim and the closed-loop run, so both publish the same fields the same way.
// (In the harness: the simulator core, libs/sim, stays free of LCM.)
#include <cstdint>

#include "endoservo/lcm_types.hpp"
#include "endoservo/sim/renderer.hpp"
#include "endoservo/sim/simulator.hpp"

namespace endoservo::harness {

/// The true tip of the frame rendered from `simulator`'s current state (`truth` is what
/// render() returned), stamped `utime` (microseconds) and numbered `frame_sequence`.
endoservo_lcm::tip_truth_t tipTruthMessage(const sim::Simulator& simulator, const sim::RenderTruth& truth,
                                           int64_t utime, int64_t frame_sequence);

}  // namespace endoservo::harness
