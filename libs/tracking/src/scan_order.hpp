#pragma once
// The order of the wide search after a loss: the centres of a grid of one box size over the
// whole image, in square rings around the last trusted position, handed out a few a frame and
// carried from frame to frame, so the search reads a bounded number of pixels a frame whatever
// the image size. Two cursors take turns: one goes round the nearest ring (the 8 cells beside
// the last position: a target that moved a box or so while hidden is found within a few
// frames), the other sweeps the rings beyond it outwards and then starts again (a target that
// re-appears anywhere is found within one sweep: ceil(2 x farCellCount() / centres a frame)
// frames). No allocation: the rings are walked, not stored.
#include "endoservo/tracking/types.hpp"

namespace endoservo::tracking {

class ScanOrder {
 public:
  /// The grid through (cx, cy) with steps (step_x, step_y) px (each at least 1) over a
  /// width x height image; (cx, cy) itself is left out (each frame's search starts there).
  void restart(double cx, double cy, double step_x, double step_y, int width, int height);
  /// The next grid centre inside the image, from the near ring and the sweep in turn; false
  /// when the grid holds none but (cx, cy).
  bool next(PointPx& out);
  /// Grid centres inside the image, (cx, cy) left out.
  int cellCount() const { return near_cells_ + far_cells_; }
  /// Those of the sweep beyond the nearest ring: the length of one sweep.
  int farCellCount() const { return far_cells_; }

 private:
  /// A cursor on the rings first_ring..last_ring: ring, and index along it (8 x ring a ring).
  struct Cursor {
    int first_ring = 1, last_ring = 1;
    int ring = 1, index = 0;
  };
  bool inside(int i, int j) const;
  /// The next centre inside the image along `c` (it holds `cells` of them, at least one).
  PointPx advance(Cursor& c) const;
  /// Centres inside the image on the rings first..last.
  int countCells(int first, int last) const;

  double cx_ = 0.0, cy_ = 0.0, step_x_ = 1.0, step_y_ = 1.0;
  int width_ = 0, height_ = 0;
  Cursor near_, far_;
  int near_cells_ = 0, far_cells_ = 0;
  bool near_turn_ = true;
};

}  // namespace endoservo::tracking
