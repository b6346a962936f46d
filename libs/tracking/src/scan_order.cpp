// The wide search's order: square rings of grid centres around the last trusted position.
#include "scan_order.hpp"

#include <algorithm>
#include <cmath>

namespace endoservo::tracking {

namespace {

/// The centre at `index` of ring `r` (8 r of them, clockwise from the top-left corner), in
/// grid units.
void ringCell(int r, int index, int& i, int& j) {
  if (index < 2 * r) {  // top edge, left to right
    i = -r + index;
    j = -r;
  } else if (index < 4 * r) {  // right edge, downwards
    i = r;
    j = -r + (index - 2 * r);
  } else if (index < 6 * r) {  // bottom edge, right to left
    i = r - (index - 4 * r);
    j = r;
  } else {  // left edge, upwards
    i = -r;
    j = r - (index - 6 * r);
  }
}

}  // namespace

void ScanOrder::restart(double cx, double cy, double step_x, double step_y, int width,
                        int height) {
  cx_ = cx;
  cy_ = cy;
  step_x_ = std::max(1.0, step_x);
  step_y_ = std::max(1.0, step_y);
  width_ = width;
  height_ = height;
  // The farthest ring holding a centre inside the image.
  const int reach_x = static_cast<int>(std::ceil(std::max(cx_, width_ - cx_) / step_x_));
  const int reach_y = static_cast<int>(std::ceil(std::max(cy_, height_ - cy_) / step_y_));
  const int max_ring = std::max({1, reach_x, reach_y});
  near_ = Cursor{1, 1, 1, 0};
  far_ = Cursor{2, std::max(2, max_ring), 2, 0};
  near_cells_ = countCells(1, 1);
  far_cells_ = max_ring >= 2 ? countCells(2, max_ring) : 0;
  near_turn_ = true;
}

bool ScanOrder::inside(int i, int j) const {
  const double x = cx_ + i * step_x_, y = cy_ + j * step_y_;
  return x >= 0.0 && y >= 0.0 && x <= width_ && y <= height_;
}

int ScanOrder::countCells(int first, int last) const {
  int n = 0;
  for (int r = first; r <= last; ++r) {
    for (int k = 0; k < 8 * r; ++k) {
      int i = 0, j = 0;
      ringCell(r, k, i, j);
      if (inside(i, j)) ++n;
    }
  }
  return n;
}

PointPx ScanOrder::advance(Cursor& c) const {
  for (;;) {  // the cursor's rings hold a centre inside the image: it comes up within a pass
    int i = 0, j = 0;
    ringCell(c.ring, c.index, i, j);
    if (++c.index >= 8 * c.ring) {
      c.index = 0;
      if (++c.ring > c.last_ring) c.ring = c.first_ring;
    }
    if (inside(i, j)) return PointPx{cx_ + i * step_x_, cy_ + j * step_y_};
  }
}

bool ScanOrder::next(PointPx& out) {
  if (near_cells_ + far_cells_ <= 0) return false;
  const bool near = far_cells_ <= 0 || (near_turn_ && near_cells_ > 0);
  near_turn_ = !near_turn_;
  out = advance(near ? near_ : far_);
  return true;
}

}  // namespace endoservo::tracking
