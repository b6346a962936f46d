#pragma once
// The guidewire: its inserted length comes from the push-pull axis, its J-shaped tip is turned
// by the rotation axis. The tip advances along the lumen centreline (with lateral play); at a
// bifurcation the side the J tip points to in the image plane, cos(rotation), picks the branch;
// pulling back retraces the path and forgets the choices made beyond the tip. A tip that cannot
// advance (branch end, aneurysm dome, a carina it points straight at) stops, and the length
// pushed beyond it is slack that buckles the wire: the force model turns it into a sharp rise.
#include <cstdint>
#include <string>
#include <vector>

#include "endoservo/core/config.hpp"
#include "endoservo/sim/phantom.hpp"

namespace endoservo::sim {

struct WireParams {
  /// Length of the bent J tip, mm (a 0.035" J wire has a 3-6 mm hook).
  double tip_length_mm = 4.0;
  /// Bend angle of the J tip, deg.
  double tip_bend_deg = 60.0;
  /// Wire diameter, mm (0.035" = 0.89 mm).
  double diameter_mm = 0.9;
  /// |cos(rotation)| below this: the J tip points out of the image plane and the wire goes
  /// straight on at a bifurcation (into an apex aneurysm, or against the carina).
  double straight_cos_max = 0.3;
  /// A side-wall aneurysm is entered when the tip crosses its neck with the bend pointing at it
  /// at least this squarely (side * cos(rotation) >= this).
  double side_entry_cos_min = 0.9;
  /// Centreline curvature (rad/mm) at which the pushed wire lies fully against the outer wall
  /// of a bend; 0.05 rad/mm is a 20 mm bend radius.
  double outer_wall_curvature_rad_mm = 0.05;
  /// Lateral wander of the wire in straight parts, as a fraction of its lateral play.
  double wobble_fraction = 0.3;
  /// Wavelength of that wander along the vessel, mm.
  double wobble_wavelength_mm = 18.0;
  /// Inserted length when the push-pull axis is at 0 mm (the tip just inside the entry).
  double initial_inserted_mm = 5.0;

  static WireParams fromConfig(const core::ConfigNode& wire);
};

/// What stops the tip, if anything.
enum class TipContact : uint8_t {
  kFree = 0,          ///< the tip follows the inserted length
  kBranchEnd = 1,     ///< pushed down a dead end (a closed branch end)
  kAneurysmDome = 2,  ///< pushed into the dome of an aneurysm
  kWall = 3,          ///< pointing straight at the carina of a bifurcation
};
const char* toString(TipContact c);

struct WireState {
  double inserted_mm = 0.0;   ///< wire length pushed into the phantom (>= 0)
  double tip_arc_mm = 0.0;    ///< arc length of the tip along its path from the entry
  double slack_mm = 0.0;      ///< inserted_mm - tip_arc_mm: length buckled behind a stopped tip
  TipContact contact = TipContact::kFree;
  int segment = 0;            ///< segment the tip is in (for an aneurysm: the one it sits on)
  int aneurysm = -1;          ///< aneurysm the tip is in, -1 if none
  Vec2 tip_mm = Vec2::Zero(); ///< the tip's end in the phantom plane
  double tip_heading_rad = 0.0;  ///< direction of the tip's end, atan2(dy, dx) in the plane
  double rotation_deg = 0.0;  ///< wire rotation (from the rotation axis)
  double turning_rad = 0.0;   ///< total |curvature| along the inserted path, rad
};

/// The drawn shape of the wire: the body from the entry to the base of the J tip, then the tip;
/// tip_mm.front() == body_mm.back(), tip_mm.back() is the tip's end.
struct WireShape {
  std::vector<Vec2> body_mm;
  std::vector<Vec2> tip_mm;
};

class Wire {
 public:
  /// `seed` fixes the lateral wander, so equal seeds give equal shapes.
  Wire(const VesselPhantom& phantom, WireParams params, uint64_t seed);

  /// Moves the wire to the axis positions; returns the new state.
  const WireState& update(double push_pull_mm, double rotation_deg);
  const WireState& state() const { return state_; }
  const WireParams& params() const { return params_; }
  /// Segments along the tip's path, entry first (an aneurysm is not listed).
  std::vector<int> pathSegments() const;
  /// The shape in the plane, sampled every `step_mm` along the body.
  WireShape shape(double step_mm) const;

 private:
  struct Piece {
    const Polyline* line = nullptr;
    double begin = 0.0;     ///< arc length on line where the path enters
    double end = 0.0;       ///< arc length on line where the path leaves (or stops)
    double full_end = 0.0;  ///< end when no side aneurysm cuts the piece short
    double offset = 0.0;    ///< path arc length at `begin`
    double radius_mm = 0.0; ///< lumen radius (dome radius for an aneurysm)
    int segment = 0;
    int aneurysm = -1;
    double pathEnd() const { return offset + end - begin; }
  };
  WireShape shape(double step_mm, bool with_body) const;
  const Piece& pieceAt(double path_s, double* local_s) const;
  double lateralOffset(const Piece& piece, double local_s, double path_s) const;
  Vec2 bodyPoint(double path_s, double extra_lateral_mm, Vec2* tangent) const;
  bool extend(double rotation_deg);
  double playOf(const Piece& p) const;

  const VesselPhantom& phantom_;
  WireParams params_;
  std::vector<Piece> pieces_;
  WireState state_;
  double wobble_phase_[2] = {0.0, 0.0};
};

}  // namespace endoservo::sim
