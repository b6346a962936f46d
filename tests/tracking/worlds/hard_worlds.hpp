#pragma once
// Worlds where X-ray is hard for the tip tracker, drawn in code from a seed (no renderer of the
// project's, no files): a wire with a radio-opaque tip marker advancing along a curved vessel
// at low dose, past clips as dark as its marker and over crossing ECG leads; pulsed frames
// where the tip jumps several box sizes; the tip leaving the frame and coming back; and a
// person-like plain target walking over a grey scene. Shared by the world tests and the
// ablation benchmark.
#include <string>
#include <vector>

#include "world_sequences.hpp"

namespace endoservo::worlds {

struct HardWorld {
  enum class Kind {
    kClutter,         ///< clips and crossing leads passing the tip, at the dose given
    kJumps,           ///< pulsed frames: every few frames the tip jumps `jump_boxes` box sizes
    kLeaveAndReturn,  ///< the tip is pushed out of the frame and pulled back into it
    kPerson,          ///< a person-like plain target (head, body, legs) walking over a scene
  };
  std::string name;
  Kind kind = Kind::kClutter;
  double noise_sd_grey = 8.0;  ///< quantum noise, grey levels (low dose: larger)
  double jump_boxes = 0.0;     ///< kJumps: the tip's move in a jump frame, in box sizes
  int frames = 90;
  unsigned seed = 1;
};

/// The standard set: clutter at three doses (two seeds each), 2, 3 and 4-box jumps at 7.5 fps,
/// leaving and coming back, and the person-like target.
std::vector<HardWorld> hardWorlds();

/// Draws the world. Frames where the target is out of view have `visible` false.
Sequence renderHardWorld(const HardWorld& world);

}  // namespace endoservo::worlds
