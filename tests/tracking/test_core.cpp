// The building blocks against values computed by hand (in the comments).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "endoservo/tracking/asms_core.hpp"

namespace endoservo::tracking::asms {
namespace {

ImageView greyView(const std::vector<uint8_t>& px, int w, int h) {
  return ImageView{px.data(), w, h, static_cast<size_t>(w), PixelFormat::kGrey8};
}

TEST(Kernel, EpanechnikovProfileAndShadow) {
  EXPECT_DOUBLE_EQ(kernelProfile(KernelProfile::kEpanechnikov, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(kernelProfile(KernelProfile::kEpanechnikov, 0.25), 0.75);
  EXPECT_DOUBLE_EQ(kernelProfile(KernelProfile::kEpanechnikov, 1.0), 0.0);  // k = 0 for r >= 1
  EXPECT_DOUBLE_EQ(kernelProfile(KernelProfile::kEpanechnikov, 1.5), 0.0);
  EXPECT_DOUBLE_EQ(kernelShadow(KernelProfile::kEpanechnikov, 0.7), 1.0);  // g = -k' = 1
  EXPECT_DOUBLE_EQ(kernelShadow(KernelProfile::kEpanechnikov, 1.2), 0.0);
}

TEST(Kernel, BiweightAndUniform) {
  EXPECT_DOUBLE_EQ(kernelProfile(KernelProfile::kBiweight, 0.5), 0.25);  // (1 - 0.5)^2
  EXPECT_DOUBLE_EQ(kernelShadow(KernelProfile::kBiweight, 0.5), 1.0);    // 2 (1 - 0.5)
  EXPECT_DOUBLE_EQ(kernelProfile(KernelProfile::kUniform, 0.9), 1.0);
  EXPECT_DOUBLE_EQ(kernelProfile(KernelProfile::kUniform, 1.0), 0.0);
}

TEST(Bins, GreyLookup) {
  BinMapper m(PixelFormat::kGrey8, 16, false);
  EXPECT_EQ(m.binCount(), 16);
  std::vector<uint8_t> px{0, 15, 16, 128, 255};
  std::vector<uint16_t> out(5);
  m.mapRect(greyView(px, 5, 1), 0, 0, 5, 1, out.data());
  EXPECT_EQ(out, (std::vector<uint16_t>{0, 0, 1, 8, 15}));
}

TEST(Bins, ColourOrderDoesNotMatter) {
  // R = 16 (bin 1), G = 0 (bin 0), B = 255 (bin 15): bin = 1 * 256 + 0 * 16 + 15 = 271.
  std::vector<uint8_t> bgr{255, 0, 16};
  std::vector<uint8_t> rgba{16, 0, 255, 7};
  uint16_t b1 = 0, b2 = 0;
  BinMapper(PixelFormat::kBgr8, 16, false)
      .mapRect(ImageView{bgr.data(), 1, 1, 3, PixelFormat::kBgr8}, 0, 0, 1, 1, &b1);
  BinMapper(PixelFormat::kRgba8, 16, false)
      .mapRect(ImageView{rgba.data(), 1, 1, 4, PixelFormat::kRgba8}, 0, 0, 1, 1, &b2);
  EXPECT_EQ(b1, 271);
  EXPECT_EQ(b2, 271);
  EXPECT_EQ(BinMapper(PixelFormat::kBgr8, 16, false).binCount(), 4096);
}

TEST(Bins, ForceGreyUsesLuminance) {
  // Y = (77 * 200 + 150 * 100 + 29 * 50) >> 8 = (15400 + 15000 + 1450) >> 8 = 124 -> bin 7.
  std::vector<uint8_t> bgr{50, 100, 200};
  uint16_t bin = 99;
  BinMapper m(PixelFormat::kBgr8, 16, true);
  EXPECT_EQ(m.binCount(), 16);
  m.mapRect(ImageView{bgr.data(), 1, 1, 3, PixelFormat::kBgr8}, 0, 0, 1, 1, &bin);
  EXPECT_EQ(bin, 7);
}

// 4x4 image; ellipse centre (2, 2), a = b = 2. Pixel centres are at 0.5 .. 3.5, so
//  - the 4 inner pixels have r = (0.5^2 + 0.5^2) / 4 = 0.125, k = 0.875;
//  - the 8 edge pixels (not corners) have r = (1.5^2 + 0.5^2) / 4 = 0.625, k = 0.375;
//  - the corners have r = 1.125: outside.
// Inner = 200 (bin 12), the rest = 50 (bin 3): mass = 4 * 0.875 + 8 * 0.375 = 6.5,
// q_12 = 3.5 / 6.5, q_3 = 3 / 6.5 (Eq. 9 with C = 1 / 6.5).
TEST(Histogram, KernelWeightedOnTinyImage) {
  std::vector<uint8_t> px(16, 50);
  px[1 * 4 + 1] = px[1 * 4 + 2] = px[2 * 4 + 1] = px[2 * 4 + 2] = 200;
  BinPlane plane;
  BinMapper mapper(PixelFormat::kGrey8, 16, false);
  plane.fill(greyView(px, 4, 4), mapper, 0, 0, 4, 4);
  Histogram h(16);
  const double mass = kernelHistogram(plane, Ellipse{2.0, 2.0, 2.0, 2.0},
                                      KernelProfile::kEpanechnikov, h);
  EXPECT_DOUBLE_EQ(mass, 6.5);
  EXPECT_NEAR(h[12], 3.5 / 6.5, 1e-12);
  EXPECT_NEAR(h[3], 3.0 / 6.5, 1e-12);
  EXPECT_EQ(h.touched().size(), 2u);
}

TEST(Histogram, PixelsOutsideThePlaneAreAbsent) {
  // Same image, but only the left half mapped: 2 inner + 4 edge pixels remain.
  std::vector<uint8_t> px(16, 50);
  px[1 * 4 + 1] = px[1 * 4 + 2] = px[2 * 4 + 1] = px[2 * 4 + 2] = 200;
  BinPlane plane;
  plane.fill(greyView(px, 4, 4), BinMapper(PixelFormat::kGrey8, 16, false), 0, 0, 2, 4);
  Histogram h(16);
  const double mass = kernelHistogram(plane, Ellipse{2.0, 2.0, 2.0, 2.0},
                                      KernelProfile::kEpanechnikov, h);
  EXPECT_DOUBLE_EQ(mass, 2 * 0.875 + 4 * 0.375);
  EXPECT_NEAR(h[12], 1.75 / 3.25, 1e-12);
}

TEST(Histogram, ThinEllipseOfFourPixelsKeepsFourColumns) {
  // A 4 px wide box gives a = 2: centres at -1.5, -0.5, 0.5, 1.5 from the axis are inside.
  std::vector<uint8_t> px(8 * 3, 0);
  BinPlane plane;
  plane.fill(greyView(px, 8, 3), BinMapper(PixelFormat::kGrey8, 16, false), 0, 0, 8, 3);
  Histogram h(16);
  const double mass =
      kernelHistogram(plane, Ellipse{4.0, 1.5, 2.0, 1.0}, KernelProfile::kUniform, h);
  EXPECT_DOUBLE_EQ(mass, 4.0);  // one row (dy = 0), four columns
}

TEST(Histogram, RingExcludesTheBox) {
  std::vector<uint8_t> px(5 * 5, 10);
  px[2 * 5 + 2] = 250;  // the box: the centre pixel only
  BinPlane plane;
  plane.fill(greyView(px, 5, 5), BinMapper(PixelFormat::kGrey8, 16, false), 0, 0, 5, 5);
  Histogram h(16);
  EXPECT_DOUBLE_EQ(ringHistogram(plane, 1, 1, 4, 4, 2, 2, 3, 3, h), 8.0);
  EXPECT_DOUBLE_EQ(h[0], 1.0);
  EXPECT_DOUBLE_EQ(h[15], 0.0);
}

TEST(Similarity, Bhattacharyya) {
  Histogram p(4), q(4);
  p.add(0, 0.5);
  p.add(1, 0.5);
  q.add(0, 1.0);
  EXPECT_NEAR(bhattacharyya(p, q), std::sqrt(0.5), 1e-12);  // sqrt(0.5 * 1) + sqrt(0.5 * 0)
  EXPECT_NEAR(bhattacharyya(p, p), 1.0, 1e-12);
}

// p = (0.25, 0.75), q = (0.5, 0.5), b = (0, 1).
// Eq. 14: w0 = sqrt(0.5 / 0.25) = 1.41421, w1 = sqrt(0.5 / 0.75) = 0.81650.
// Background ratio: rho_q = sqrt(0.125) + sqrt(0.375) = 0.96593, rho_b = sqrt(0.75) = 0.86603;
//   w0 = 1.41421 / 0.96593 - 0 = 1.46410, w1 = 0.81650 / 0.96593 - sqrt(1 / 0.75) / 0.86603
//      = 0.84530 - 1.33333 < 0 -> 0.
TEST(Weights, Eq14AndBackgroundRatio) {
  Histogram p(2), q(2), b(2);
  p.add(0, 0.25);
  p.add(1, 0.75);
  q.add(0, 0.5);
  q.add(1, 0.5);
  b.add(1, 1.0);
  std::vector<double> w(2, -1.0);
  binWeights(p, q, nullptr, w);
  EXPECT_NEAR(w[0], 1.41421356, 1e-8);
  EXPECT_NEAR(w[1], 0.81649658, 1e-8);
  binWeights(p, q, &b, w);
  EXPECT_NEAR(w[0], 1.46410162, 1e-7);
  EXPECT_DOUBLE_EQ(w[1], 0.0);
  // Half and half: w0 = 0.5 * 1.46410 + 0.5 * 1.41421, w1 = 0.5 * 0 + 0.5 * 0.81650.
  binWeights(p, q, &b, w, 0.5);
  EXPECT_NEAR(w[0], 0.5 * 1.46410162 + 0.5 * 1.41421356, 1e-7);
  EXPECT_NEAR(w[1], 0.5 * 0.81649658, 1e-8);
}

// 5x5 plane; kernel centre (2.5, 2.5), a = b = 1.6 (a^2 = 2.56): the 3x3 block around the centre
// pixel is inside (squared distances 0, 1, 2). Weight 1 on bin A = the right column (3, 1),
// (3, 2), (3, 3) and the centre (2, 2); weight 0 elsewhere. Epanechnikov, g = 1:
//   G = 4; sum x w g = 3 * 3.5 + 2.5 = 13 -> cx = 3.25; sum y w g = 1.5 + 2.5 + 3.5 + 2.5 = 10
//   -> cy = 2.5 (Eq. 16/20).
//   r: (3, 2): 1 / 2.56 = 0.390625; (3, 1), (3, 3): 2 / 2.56 = 0.78125; centre 0.
//   sum w k = 0.609375 + 2 * 0.21875 + 1 = 2.046875; sum w g r = 0.390625 + 1.5625 = 1.953125.
//   Eq. 21 with Eq. 19's term: h1 = h0 (1 - 2.046875 / 4 + 1.953125 / 4) = 0.9765625 h0.
//   Moment form (target axes = kernel axes): h1 = sqrt(2 * 1.953125 / 4) h0 = 0.98821 h0.
TEST(Step, OneJointPositionScaleStep) {
  std::vector<uint8_t> px(25, 0);
  px[1 * 5 + 3] = px[2 * 5 + 3] = px[3 * 5 + 3] = px[2 * 5 + 2] = 255;  // bin 15 = A
  BinPlane plane;
  plane.fill(greyView(px, 5, 5), BinMapper(PixelFormat::kGrey8, 16, false), 0, 0, 5, 5);
  std::vector<double> weights(16, 0.0);
  weights[15] = 1.0;
  const Ellipse e{2.5, 2.5, 1.6, 1.6};
  const StepSums s = stepSums(plane, e, 1.6, 1.6, KernelProfile::kEpanechnikov, weights);
  EXPECT_EQ(s.pixels, 9);
  EXPECT_DOUBLE_EQ(s.G, 4.0);
  EXPECT_NEAR(s.wk, 2.046875, 1e-12);
  EXPECT_NEAR(s.wgr, 1.953125, 1e-12);
  double cx = 0, cy = 0, h1 = 0;
  ASSERT_TRUE(stepFromSums(s, ScaleUpdate::kPaper, 2.0, cx, cy, h1));
  EXPECT_NEAR(cx, 3.25, 1e-12);
  EXPECT_NEAR(cy, 2.5, 1e-12);
  EXPECT_NEAR(h1, 2.0 * 0.9765625, 1e-12);
  ASSERT_TRUE(stepFromSums(s, ScaleUpdate::kMoment, 1.0, cx, cy, h1));
  EXPECT_NEAR(h1, std::sqrt(0.9765625), 1e-12);
}

TEST(Step, NoWeightedPixelIsNoStep) {
  std::vector<uint8_t> px(25, 0);
  BinPlane plane;
  plane.fill(greyView(px, 5, 5), BinMapper(PixelFormat::kGrey8, 16, false), 0, 0, 5, 5);
  std::vector<double> weights(16, 0.0);
  const StepSums s =
      stepSums(plane, Ellipse{2.5, 2.5, 1.6, 1.6}, 1.6, 1.6, KernelProfile::kEpanechnikov, weights);
  double cx = 7, cy = 7, h1 = 7;
  EXPECT_FALSE(stepFromSums(s, ScaleUpdate::kMoment, 1.0, cx, cy, h1));
}

}  // namespace
}  // namespace endoservo::tracking::asms
