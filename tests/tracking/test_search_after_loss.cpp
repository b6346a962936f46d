// The search after a loss: a bounded part of the image a frame (mean-shift starts and pixels
// read do not grow with the image), carried from frame to frame nearest the last position
// first, over the whole image, so a target that re-appears far away is found within a bounded
// number of frames; every frame before that is reported lost.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include "endoservo/tracking/asms_tracker.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "mean_shift.hpp"
#include "scan_order.hpp"
#include "synthetic_frames.hpp"

namespace endoservo::tracking {
namespace {

using testing::drawGrey;

// The near ring and the sweep take turns: in 2 x farCellCount() centres the sweep hands out
// every centre beyond the near ring once, outwards, and the near ring goes round and round;
// together they cover every centre inside the image.
TEST(ScanOrder, OneSweepCoversEveryCellTheNearRingInTurn) {
  ScanOrder scan;
  const double cx = 50.0, cy = 70.0, step = 20.0;
  scan.restart(cx, cy, step, step, 200, 160);
  // Columns 50 + 20 i in [0, 200]: i = -2..7 (10); rows 70 + 20 j in [0, 160]: j = -3..4 (8).
  ASSERT_EQ(scan.cellCount(), 10 * 8 - 1);
  ASSERT_EQ(scan.farCellCount(), 10 * 8 - 9);
  std::set<std::pair<int, int>> far, near;
  int last_ring = 0;
  PointPx first_far{};
  for (int k = 0; k < 2 * scan.farCellCount(); ++k) {
    PointPx p;
    ASSERT_TRUE(scan.next(p));
    EXPECT_GE(p.x, 0.0);
    EXPECT_LE(p.x, 200.0);
    EXPECT_GE(p.y, 0.0);
    EXPECT_LE(p.y, 160.0);
    const int i = static_cast<int>(std::lround((p.x - cx) / step));
    const int j = static_cast<int>(std::lround((p.y - cy) / step));
    const int ring = std::max(std::abs(i), std::abs(j));
    ASSERT_GE(ring, 1) << "the start itself is searched every frame, not scanned";
    ASSERT_EQ(ring == 1, k % 2 == 0) << "the near ring and the sweep take turns";
    if (ring == 1) {
      near.insert({i, j});
      continue;
    }
    if (far.empty()) first_far = p;
    EXPECT_TRUE(far.insert({i, j}).second) << "cell (" << i << ", " << j << ") twice";
    EXPECT_GE(ring, last_ring) << "a farther ring before a nearer one";
    last_ring = ring;
  }
  EXPECT_EQ(near.size(), 8u);
  EXPECT_EQ(static_cast<int>(far.size()), scan.farCellCount());
  PointPx again;
  ASSERT_TRUE(scan.next(again));  // the near ring's turn
  ASSERT_TRUE(scan.next(again));  // the sweep again from its nearest ring
  EXPECT_EQ(again.x, first_far.x);
  EXPECT_EQ(again.y, first_far.y);
}

// A grid whose only centre is the start has nothing to scan.
TEST(ScanOrder, NothingToScanWhenTheBoxCoversTheImage) {
  ScanOrder scan;
  scan.restart(30.0, 20.0, 100.0, 100.0, 60, 40);
  EXPECT_EQ(scan.cellCount(), 0);
  PointPx p;
  EXPECT_FALSE(scan.next(p));
}

/// Pixels the search reads in each of `frames` frames without the target, and the starts of
/// each, after a model built on a 24 px target in a `size` x `size` image.
struct SearchWork {
  std::vector<uint64_t> pixels;
  std::vector<int> starts;
};

SearchWork searchWithoutTarget(int size, int starts_per_frame, int frames) {
  TrackerParams params;
  MeanShift search(params);
  const double cx = 0.5 * size, cy = 0.5 * size;
  const cv::Mat with = drawGrey(size, size, cx, cy, 24, 24, 80, 210, 15, 3);
  EXPECT_TRUE(search.init(viewOf(with), Box{cx, cy, 24, 24}));
  const cv::Mat without = drawGrey(size, size, -100, -100, 24, 24, 80, 210, 15, 4);
  ScanOrder scan;
  const Pose last{cx, cy, 1.0};
  search.restartScan(scan, last);
  SearchWork work;
  for (int k = 0; k < frames; ++k) {
    search.beginFrame();
    const uint64_t before = search.pixelsMapped();
    const MeanShift::Search found = search.searchScan(viewOf(without), last, scan, starts_per_frame);
    search.endFrame();
    EXPECT_FALSE(found.found) << "frame " << k << ": a target found where there is none";
    work.pixels.push_back(search.pixelsMapped() - before);
    work.starts.push_back(found.starts);
  }
  return work;
}

// Each frame of the search reads the same few box areas of pixels, on a 640 px image as on a
// 2048 px one: the starts a frame are the budget, each start maps its region once.
TEST(SearchAfterLoss, WorkPerFrameIsBoundedWhateverTheImageSize) {
  const int budget = 4;
  const double box_area = 24.0 * 24.0;
  const SearchWork small = searchWithoutTarget(640, budget, 10);
  const SearchWork large = searchWithoutTarget(2048, budget, 10);
  for (size_t k = 0; k < small.pixels.size(); ++k) {
    EXPECT_EQ(small.starts[k], budget) << "frame " << k;
    EXPECT_EQ(large.starts[k], budget) << "frame " << k;
    // A start's region: the kernel (1.3 x 1.05 the box) and half a box of reach each side.
    EXPECT_LE(static_cast<double>(large.pixels[k]), budget * 8.0 * box_area) << "frame " << k;
    EXPECT_EQ(small.pixels[k], large.pixels[k]) << "frame " << k;
  }
}

/// Frames from the re-appearance until the tracker (with `params`) tracks a target hidden for
/// a few frames at (60, 60) of a 640 x 480 image and back at (580, 420); -1 if not within
/// `limit` frames. Every frame before it must be reported lost.
int framesToRefind(const TrackerParams& params, int limit) {
  const int W = 640, H = 480;
  AsmsTracker t(params);
  t.init(viewOf(drawGrey(W, H, 60, 60, 24, 24, 80, 210, 15, 21)), Box{60, 60, 24, 24});
  for (int i = 0; i < 3; ++i) {
    const TrackResult r = t.update(viewOf(drawGrey(W, H, -100, -100, 24, 24, 80, 210, 15, 30 + i)));
    EXPECT_EQ(r.status, TrackStatus::kLost) << "hidden frame " << i;
  }
  for (int i = 0; i < limit; ++i) {
    const TrackResult r = t.update(viewOf(drawGrey(W, H, 580, 420, 24, 24, 80, 210, 15, 40 + i)));
    if (r.status == TrackStatus::kTracking) {
      EXPECT_LE(std::hypot(r.box.cx - 580, r.box.cy - 420), 3.0) << "frame " << i;
      return i + 1;
    }
    EXPECT_EQ(r.status, TrackStatus::kLost)
        << "frame " << i << ": a box given before the target is found (" << r.status_text << ")";
  }
  return -1;
}

/// One sweep of the scan over the image from (60, 60), a 24 px grid, in frames of
/// `starts` starts (one of them at the last position, the others shared by the near ring and
/// the sweep): the bound on the frames to re-find.
int sweepFrames(int starts) {
  ScanOrder scan;
  scan.restart(60, 60, 24, 24, 640, 480);
  return (2 * scan.farCellCount() + starts - 2) / (starts - 1);
}

// A target that re-appears across the image is found again within one sweep of the scan (plus
// the frame the sweep reaches it), for the histogram search and for the marker search.
TEST(SearchAfterLoss, TargetFarAwayIsFoundWithinOneSweep) {
  TrackerParams histogram;
  histogram.marker_centring = false;
  histogram.tip_search = false;
  TrackerParams marker;  // the defaults: the bright blob is taken as a marker
  for (const TrackerParams& params : {histogram, marker}) {
    const int bound = sweepFrames(params.reacquire_starts_per_frame) + 1;
    const int frames = framesToRefind(params, 2 * bound);
    EXPECT_GT(frames, 0) << "not found within " << 2 * bound << " frames";
    EXPECT_LE(frames, bound) << "marker_centring " << params.marker_centring;
  }
}

}  // namespace
}  // namespace endoservo::tracking
