// The status policies of the three locators: what each takes as lost or low confidence.
#include <gtest/gtest.h>

#include "histogram_locator.hpp"
#include "marker_locator.hpp"
#include "wire_tip_locator.hpp"

namespace endoservo::tracking {
namespace {

LocatorResult fix(bool found, double strength = 1.0, bool doubtful = false) {
  LocatorResult r;
  r.found = found;
  r.strength = strength;
  r.doubtful = doubtful;
  return r;
}

class LocatorStatus : public ::testing::Test {
 protected:
  TrackerParams params;  // low confidence below 0.5, lost below 0.3
  MeanShift search{params};
};

TEST_F(LocatorStatus, HistogramGoesBySimilarityAndTheScaleCheck) {
  const HistogramLocator loc(params, search);
  EXPECT_EQ(loc.status(fix(true), 0.8, true), TrackStatus::kTracking);
  EXPECT_EQ(loc.status(fix(true), 0.4, true), TrackStatus::kLowConfidence);
  EXPECT_EQ(loc.status(fix(true), 0.2, true), TrackStatus::kLost);
  EXPECT_EQ(loc.status(fix(true, 1.0, /*doubtful=*/true), 0.8, true),
            TrackStatus::kLowConfidence);
  EXPECT_EQ(loc.status(fix(false), 0.8, true), TrackStatus::kLost);
  EXPECT_EQ(loc.status(fix(true), 0.8, /*in_view=*/false), TrackStatus::kLost);
}

TEST_F(LocatorStatus, MarkerGoesByTheBlobNotTheSimilarity) {
  const MarkerLocator loc(params, search);
  // A box mostly background: a low similarity says nothing about the marker.
  EXPECT_EQ(loc.status(fix(true), 0.1, true), TrackStatus::kTracking);
  EXPECT_EQ(loc.status(fix(true, 0.4), 0.9, true), TrackStatus::kLowConfidence);
  EXPECT_EQ(loc.status(fix(true, 1.0, /*jumped=*/true), 0.9, true),
            TrackStatus::kLowConfidence);
  EXPECT_EQ(loc.status(fix(false), 0.9, true), TrackStatus::kLost);
  EXPECT_EQ(loc.status(fix(true), 0.9, /*in_view=*/false), TrackStatus::kLost);
}

TEST_F(LocatorStatus, WireTipGoesByTheFreeEndAndTheSimilarity) {
  const WireTipLocator loc(params, search);
  EXPECT_EQ(loc.status(fix(true), 0.8, true), TrackStatus::kTracking);
  // A low similarity is doubt, never a loss: the free end was found.
  EXPECT_EQ(loc.status(fix(true), 0.1, true), TrackStatus::kLowConfidence);
  EXPECT_EQ(loc.status(fix(true, 0.4), 0.8, true), TrackStatus::kLowConfidence);
  EXPECT_EQ(loc.status(fix(true, 1.0, /*clamped=*/true), 0.8, true),
            TrackStatus::kLowConfidence);
  EXPECT_EQ(loc.status(fix(false), 0.8, true), TrackStatus::kLost);
  EXPECT_EQ(loc.status(fix(true), 0.8, /*in_view=*/false), TrackStatus::kLost);
}

}  // namespace
}  // namespace endoservo::tracking
