#include "hard_worlds.hpp"

#include <algorithm>
#include <cmath>
#include <random>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace endoservo::worlds {

namespace {

constexpr int kWidthPx = 640;
constexpr int kHeightPx = 480;
// Grey levels of the fluoroscopy worlds: background, wire, tip marker, clips, leads.
constexpr double kBackgroundGrey = 165.0;
constexpr double kShadingGrey = 14.0;
constexpr double kWireGrey = 115.0;  // faint: a thin guidewire at low dose
constexpr double kMarkerGrey = 45.0;
constexpr double kMarkerFlickerGrey = 15.0;  // the marker's level varies by this much (dose, blur)
constexpr double kClipGrey = 40.0;   // darker than the marker: a histogram cannot tell
constexpr double kLeadGrey = 90.0;
constexpr int kWireThicknessPx = 3;
constexpr int kMarkerThicknessPx = 7;
constexpr double kMarkerLengthPx = 14.0;
constexpr double kBoxSidePx = 32.0;
constexpr int kJpegQuality = 88;
// The tip's advance per frame at 30 fps (px) in the clutter worlds, and the pulsed worlds'
// frame step (7.5 fps keeps every 4th frame).
constexpr double kClutterSpeedPx = 6.0;
constexpr int kPulsedFrameStep = 4;
// No clutter within this distance (px) of the first frame's tip.
constexpr double kFirstTipClearancePx = 40.0;

using Path = std::vector<cv::Point2d>;

/// A vessel's centreline: 1 px steps from the right border, heading left, turning smoothly.
Path vesselPath(std::mt19937& rng, double length_px, bool stay_in_frame) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Path p;
  cv::Point2d at{kWidthPx - 1.0, 160.0 + 160.0 * u(rng)};
  double heading = M_PI + (u(rng) - 0.5) * 0.5;
  const double a1 = (stay_in_frame ? 0.004 : 0.0005) + 0.004 * u(rng), f1 = 0.004 + 0.006 * u(rng), ph = 6.28 * u(rng);
  for (double s = 0; s < length_px; s += 1.0) {
    p.push_back(at);
    heading += a1 * std::sin(f1 * s + ph);
    // Stay inside the frame: turn back towards its centre near the borders.
    const cv::Point2d to_centre{kWidthPx / 2.0 - at.x, kHeightPx / 2.0 - at.y};
    const bool near_border =
        stay_in_frame && (at.y < 60 || at.y > kHeightPx - 60 || at.x < 60);
    if (near_border) {
      const double want = std::atan2(to_centre.y, to_centre.x);
      heading += 0.02 * std::remainder(want - heading, 2.0 * M_PI);
    }
    at += cv::Point2d{std::cos(heading), std::sin(heading)};
  }
  return p;
}

cv::Point2d pathAt(const Path& p, double s) {
  const int i = std::clamp(static_cast<int>(s), 0, static_cast<int>(p.size()) - 1);
  return p[static_cast<size_t>(i)];
}

cv::Point2d normalAt(const Path& p, double s) {
  const cv::Point2d d = pathAt(p, s + 3) - pathAt(p, s - 3);
  const double n = std::max(1e-9, std::hypot(d.x, d.y));
  return {-d.y / n, d.x / n};
}

struct Clutter {
  std::vector<cv::RotatedRect> clips;
  std::vector<std::vector<cv::Point>> leads;
};

/// Clips beside the tip's way and leads crossing it, where the tip passes between frames
/// s_from and s_to of its arc length.
Clutter clutterAlong(std::mt19937& rng, const Path& p, double s_from, double s_to) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Clutter c;
  for (int i = 0; i < 6; ++i) {
    const double s = s_from + (s_to - s_from) * (i + 0.5) / 6.0;
    const double side = (u(rng) < 0.5 ? -1.0 : 1.0) * (10.0 + 10.0 * u(rng));
    const cv::Point2d at = pathAt(p, s) + side * normalAt(p, s);
    c.clips.emplace_back(cv::Point2f(static_cast<float>(at.x), static_cast<float>(at.y)),
                         cv::Size2f(15.0f, 7.0f), static_cast<float>(180.0 * u(rng)));
  }
  const cv::Point2d first_tip = pathAt(p, s_from - kFirstTipClearancePx);
  for (int i = 0; i < 4; ++i) {
    // Leads cross the way ahead, never through the first frame's box (the operator marks a
    // tip that stands clear).
    for (int attempt = 0; attempt < 20; ++attempt) {
      const double s = s_from + (s_to - s_from) * (i + 0.25 + 0.5 * u(rng)) / 4.0;
      const cv::Point2d at = pathAt(p, s);
      const cv::Point2d n = normalAt(p, s);
      const double turn = (u(rng) - 0.5) * 0.8;  // rad off the normal: crossings at 65-90 deg
      const cv::Point2d d{std::cos(turn) * n.x - std::sin(turn) * n.y,
                          std::sin(turn) * n.x + std::cos(turn) * n.y};
      const cv::Point2d rel = first_tip - at;
      if (std::abs(rel.x * d.y - rel.y * d.x) < kFirstTipClearancePx) continue;
      std::vector<cv::Point> lead;
      for (double t = -400; t <= 400; t += 12) {
        const cv::Point2d q = at + t * d + (u(rng) - 0.5) * 6.0 * cv::Point2d{-d.y, d.x};
        lead.emplace_back(static_cast<int>(q.x), static_cast<int>(q.y));
      }
      c.leads.push_back(lead);
      break;
    }
  }
  return c;
}

/// Fills `noise` with normal noise of sd `sd` from the world's own generator (OpenCV's
/// cv::randn draws from a process-wide one, so a world would depend on what ran before it).
void addNoise(cv::Mat& noise, double sd, std::mt19937& rng) {
  std::normal_distribution<float> n(0.0f, static_cast<float>(sd));
  for (int y = 0; y < noise.rows; ++y) {
    float* row = noise.ptr<float>(y);
    for (int x = 0; x < noise.cols; ++x) row[x] = n(rng);
  }
}

cv::Mat background(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  cv::Mat bg(kHeightPx, kWidthPx, CV_32F);
  double fx[3], fy[3], ph[3];
  for (int k = 0; k < 3; ++k) {
    fx[k] = 0.004 + 0.01 * u(rng);
    fy[k] = 0.004 + 0.01 * u(rng);
    ph[k] = 6.28 * u(rng);
  }
  for (int y = 0; y < kHeightPx; ++y) {
    for (int x = 0; x < kWidthPx; ++x) {
      double v = kBackgroundGrey;
      for (int k = 0; k < 3; ++k) v += kShadingGrey / 3.0 * std::sin(fx[k] * x + fy[k] * y + ph[k]);
      bg.at<float>(y, x) = static_cast<float>(v);
    }
  }
  return bg;
}

/// One fluoroscopy frame with the tip at arc length s (the wire drawn from the path's start).
cv::Mat drawWireFrame(const cv::Mat& bg, const Path& p, double s, const Clutter& c,
                      double noise_sd, std::mt19937& rng) {
  cv::Mat f = bg.clone();
  for (const auto& lead : c.leads) {
    cv::polylines(f, lead, false, cv::Scalar(kLeadGrey), 5, cv::LINE_AA);
  }
  for (const auto& clip : c.clips) cv::ellipse(f, clip, cv::Scalar(kClipGrey), cv::FILLED, cv::LINE_AA);
  std::vector<cv::Point> wire, marker;
  for (double t = 0; t <= s; t += 2.0) {
    const cv::Point2d q = pathAt(p, t);
    (t >= s - kMarkerLengthPx ? marker : wire).emplace_back(static_cast<int>(q.x), static_cast<int>(q.y));
    if (t >= s - kMarkerLengthPx && marker.size() == 1) wire.push_back(marker.front());
  }
  if (wire.size() > 1) cv::polylines(f, wire, false, cv::Scalar(kWireGrey), kWireThicknessPx, cv::LINE_AA);
  if (marker.size() > 1) {
    std::uniform_real_distribution<double> flicker(0.0, kMarkerFlickerGrey);
    cv::polylines(f, marker, false, cv::Scalar(kMarkerGrey + flicker(rng)), kMarkerThicknessPx,
                  cv::LINE_AA);
  }
  cv::GaussianBlur(f, f, cv::Size(0, 0), 1.0);
  cv::Mat noise(f.size(), CV_32F);
  addNoise(noise, noise_sd, rng);
  f += noise;
  cv::Mat out;
  f.convertTo(out, CV_8U);
  std::vector<uchar> jpeg;
  cv::imencode(".jpg", out, jpeg, {cv::IMWRITE_JPEG_QUALITY, kJpegQuality});
  return cv::imdecode(jpeg, cv::IMREAD_GRAYSCALE);
}

bool inside(const cv::Point2d& q, double margin) {
  return q.x >= margin && q.y >= margin && q.x < kWidthPx - margin && q.y < kHeightPx - margin;
}

/// The tip's arc length in each frame of a world.
std::vector<double> tipArcs(const HardWorld& w, double start) {
  std::vector<double> s;
  for (int k = 0; k < w.frames; ++k) {
    switch (w.kind) {
      case HardWorld::Kind::kClutter:
        s.push_back(start + kClutterSpeedPx * k);
        break;
      case HardWorld::Kind::kJumps:
        // 7.5 fps: a slow push (a quarter box a frame), and every 5th frame a fast push that
        // moves the tip jump_boxes box sizes since the frame before.
        s.push_back(k == 0 ? start
                           : s.back() + (k % 5 == 0 ? w.jump_boxes * kBoxSidePx
                                                    : 0.25 * kPulsedFrameStep / 4.0 * kBoxSidePx));
        break;
      case HardWorld::Kind::kLeaveAndReturn: {
        // Out and back: the push runs past the frame's edge, then the pull brings it back.
        const double half = 0.5 * w.frames;
        const double phase = k < half ? k : w.frames - 1 - k;
        s.push_back(start + 10.0 * phase);
        break;
      }
      case HardWorld::Kind::kPerson:
        s.push_back(0.0);
        break;
    }
  }
  return s;
}

Sequence renderWireWorld(const HardWorld& w) {
  std::mt19937 rng(w.seed);
  const Path path = vesselPath(rng, 1400.0, w.kind != HardWorld::Kind::kLeaveAndReturn);
  const std::vector<double> arcs =
      tipArcs(w, w.kind == HardWorld::Kind::kLeaveAndReturn ? 300.0 : 150.0);
  const double s_max = *std::max_element(arcs.begin(), arcs.end());
  Clutter clutter;
  if (w.kind == HardWorld::Kind::kClutter) clutter = clutterAlong(rng, path, arcs.front() + kFirstTipClearancePx, s_max);
  const cv::Mat bg = background(rng);
  Sequence seq;
  seq.name = w.name;
  seq.world = "hard";
  for (const double s : arcs) {
    seq.frames.push_back(drawWireFrame(bg, path, s, clutter, w.noise_sd_grey, rng));
    const cv::Point2d c = pathAt(path, s - 0.5 * kMarkerLengthPx);
    seq.truth.push_back(tracking::Box{c.x, c.y, kBoxSidePx, kBoxSidePx});
    // In view: at least half its box inside the image (the tracker's own test of a target
    // that left).
    seq.visible.push_back(inside(c, 0.0));
  }
  return seq;
}

/// A person-like figure (head, body, two swinging legs) walking left to right over a grey
/// scene of soft blobs with levels like its own.
Sequence renderPerson(const HardWorld& w) {
  std::mt19937 rng(w.seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  cv::Mat scene = background(rng);
  for (int i = 0; i < 40; ++i) {
    const cv::Point c(static_cast<int>(kWidthPx * u(rng)), static_cast<int>(kHeightPx * u(rng)));
    cv::circle(scene, c, static_cast<int>(8 + 25 * u(rng)), cv::Scalar(110 + 100 * u(rng)), cv::FILLED, cv::LINE_AA);
  }
  cv::GaussianBlur(scene, scene, cv::Size(0, 0), 3.0);
  Sequence seq;
  seq.name = w.name;
  seq.world = "hard";
  const double y_feet = 330.0, height = 70.0;
  for (int k = 0; k < w.frames; ++k) {
    cv::Mat f = scene.clone();
    const double x = 120.0 + 3.0 * k, swing = 8.0 * std::sin(0.4 * k);
    const double top = y_feet - height;
    cv::line(f, {static_cast<int>(x), static_cast<int>(top + 40)}, {static_cast<int>(x - swing), static_cast<int>(y_feet)}, cv::Scalar(60), 6, cv::LINE_AA);
    cv::line(f, {static_cast<int>(x), static_cast<int>(top + 40)}, {static_cast<int>(x + swing), static_cast<int>(y_feet)}, cv::Scalar(60), 6, cv::LINE_AA);
    cv::rectangle(f, cv::Rect(static_cast<int>(x - 8), static_cast<int>(top + 12), 16, 30), cv::Scalar(75), cv::FILLED);
    cv::circle(f, {static_cast<int>(x), static_cast<int>(top + 6)}, 6, cv::Scalar(95), cv::FILLED, cv::LINE_AA);
    cv::Mat noise(f.size(), CV_32F);
    addNoise(noise, w.noise_sd_grey, rng);
    f += noise;
    cv::Mat out;
    f.convertTo(out, CV_8U);
    seq.frames.push_back(out);
    seq.truth.push_back(tracking::Box{x, top + 0.5 * height, 20.0, height});
    seq.visible.push_back(true);
  }
  return seq;
}

}  // namespace

std::vector<HardWorld> hardWorlds() {
  std::vector<HardWorld> v;
  const double doses[] = {6.0, 12.0, 18.0};
  for (int d = 0; d < 3; ++d) {
    for (unsigned k = 0; k < 2; ++k) {
      HardWorld w;
      w.name = "hard_clutter_noise" + std::to_string(static_cast<int>(doses[d])) + "_" + std::to_string(k);
      w.kind = HardWorld::Kind::kClutter;
      w.noise_sd_grey = doses[d];
      w.frames = 100;
      w.seed = 1901 + 10 * d + k;
      v.push_back(w);
    }
  }
  for (int boxes : {2, 3, 4}) {
    HardWorld w;
    w.name = "hard_jumps_" + std::to_string(boxes) + "box_7fps";
    w.kind = HardWorld::Kind::kJumps;
    w.jump_boxes = boxes;
    w.frames = 26;
    w.seed = 1950 + boxes;
    v.push_back(w);
  }
  {
    HardWorld w;
    w.name = "hard_leave_and_return";
    w.kind = HardWorld::Kind::kLeaveAndReturn;
    w.frames = 120;
    w.seed = 1961;
    v.push_back(w);
  }
  {
    HardWorld w;
    w.name = "hard_person";
    w.kind = HardWorld::Kind::kPerson;
    w.noise_sd_grey = 6.0;
    w.frames = 100;
    w.seed = 1971;
    v.push_back(w);
  }
  return v;
}

Sequence renderHardWorld(const HardWorld& w) {
  return w.kind == HardWorld::Kind::kPerson ? renderPerson(w) : renderWireWorld(w);
}

}  // namespace endoservo::worlds
