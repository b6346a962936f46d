#include "endoservo/sim/renderer.hpp"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <vector>

#include "endoservo/sim/error.hpp"

namespace endoservo::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;
// Fixed-point fraction bits for OpenCV drawing: 1/16 px positions, so slow motion is smooth.
constexpr int kDrawShift = 4;
constexpr double kDrawScale = 1 << kDrawShift;
// The noise field is stored as int8 N(0,1) * kNoiseScale (clipped at +-127, i.e. ~8 sd).
constexpr double kNoiseScale = 16.0;
// Margin of the noise field beyond the image: each frame reads it at a random offset in it.
constexpr int kNoiseMargin = 64;
// Cells of the smooth anatomy-like shading across the image.
constexpr int kShadingCells = 7;
// Colours of the camera-on-phantom style (BGR): a light table, clear silicone walls, a lumen
// filled with red dye (or clear water when "faint"), a dark wire.
const cv::Scalar kCameraTable(200, 205, 212);
const cv::Scalar kCameraWall(150, 162, 178);
const cv::Scalar kCameraLumenFilled(70, 70, 190);
const cv::Scalar kCameraLumenFaint(182, 186, 196);
// Thickness of the silicone wall seen by the camera, mm.
constexpr double kCameraWallMm = 0.7;

cv::Point toCv(const Vec2& px) {
  // Our pixel (i, j) covers [i, i+1); OpenCV's drawing coordinates are pixel centres.
  return cv::Point(static_cast<int>(std::lround((px.x() - 0.5) * kDrawScale)),
                   static_cast<int>(std::lround((px.y() - 0.5) * kDrawScale)));
}

int thicknessPx(double width_mm, double mm_per_px) {
  return std::max(1, static_cast<int>(std::lround(width_mm / mm_per_px)));
}

cv::Scalar grey(double g) { return cv::Scalar(g, g, g); }

Vec2 readVec(const core::ConfigNode& n, const std::string& key) {
  if (!n.has(key)) n.fail(key, "required key is missing");
  const YAML::Node v = n.yaml()[key];
  if (!v.IsSequence() || v.size() != 2)
    throw core::ConfigError(n.file(), n.path() + "." + key, v.Mark().line + 1, "must be [x, y]");
  try {
    return Vec2(v[0].as<double>(), v[1].as<double>());
  } catch (const YAML::Exception&) {
    throw core::ConfigError(n.file(), n.path() + "." + key, v.Mark().line + 1,
                            "must hold two numbers");
  }
}

// Breathing is a translation plus an isotropic scale, so the warp separates: each output row
// reads one interpolated source row, each output column one pair of source columns. This is
// several times cheaper than a general cv::warpAffine at 1024x1024. `s` and `t` map source to
// destination in pixel-corner coordinates (p' = s p + t); borders replicate.
void warpScaleTranslate(const cv::Mat& src, cv::Mat& dst, double s, double tx, double ty) {
  constexpr int kFracBits = 7;  // bilinear weights in 1/128: under a grey level of error
  constexpr int kOne = 1 << kFracBits;
  const int w = src.cols, h = src.rows, ch = src.channels();
  // Source coordinate (pixel-centre convention) of destination pixel centre i: ((i + 0.5 - t) / s) - 0.5.
  std::vector<int> x0(static_cast<std::size_t>(w)), wx(static_cast<std::size_t>(w));
  for (int x = 0; x < w; ++x) {
    const double sx = std::clamp((x + 0.5 - tx) / s - 0.5, 0.0, w - 1.0);
    const int i = std::min(static_cast<int>(sx), w - 2 < 0 ? 0 : w - 2);
    x0[static_cast<std::size_t>(x)] = i * ch;
    wx[static_cast<std::size_t>(x)] = static_cast<int>(std::lround((sx - i) * kOne));
  }
  std::vector<int> row(static_cast<std::size_t>(w * ch + ch));
  if (ch == 1) {
    // Grey: the common case, with the inner loops free of the channel loop.
    std::vector<uint16_t> r16(static_cast<std::size_t>(w + 1));
    for (int y = 0; y < h; ++y) {
      const double sy = std::clamp((y + 0.5 - ty) / s - 0.5, 0.0, h - 1.0);
      const int j = std::min(static_cast<int>(sy), h - 2 < 0 ? 0 : h - 2);
      const int fy = static_cast<int>(std::lround((sy - j) * kOne));
      const uint8_t* r0 = src.ptr<uint8_t>(j);
      const uint8_t* r1 = src.ptr<uint8_t>(std::min(j + 1, h - 1));
      for (int i = 0; i < w; ++i)
        r16[static_cast<std::size_t>(i)] = static_cast<uint16_t>(r0[i] * (kOne - fy) + r1[i] * fy);
      r16[static_cast<std::size_t>(w)] = r16[static_cast<std::size_t>(w - 1)];
      uint8_t* out = dst.ptr<uint8_t>(y);
      const uint16_t* rr = r16.data();
      for (int x = 0; x < w; ++x) {
        const int base = x0[static_cast<std::size_t>(x)], fx = wx[static_cast<std::size_t>(x)];
        out[x] = static_cast<uint8_t>((rr[base] * (kOne - fx) + rr[base + 1] * fx + (1 << (2 * kFracBits - 1))) >>
                                      (2 * kFracBits));
      }
    }
    return;
  }
  for (int y = 0; y < h; ++y) {
    const double sy = std::clamp((y + 0.5 - ty) / s - 0.5, 0.0, h - 1.0);
    const int j = std::min(static_cast<int>(sy), h - 2 < 0 ? 0 : h - 2);
    const int fy = static_cast<int>(std::lround((sy - j) * kOne));
    const uint8_t* r0 = src.ptr<uint8_t>(j);
    const uint8_t* r1 = src.ptr<uint8_t>(std::min(j + 1, h - 1));
    for (int i = 0; i < w * ch; ++i) row[static_cast<std::size_t>(i)] = r0[i] * (kOne - fy) + r1[i] * fy;
    for (int c = 0; c < ch; ++c) row[static_cast<std::size_t>(w * ch + c)] = row[static_cast<std::size_t>((w - 1) * ch + c)];
    uint8_t* out = dst.ptr<uint8_t>(y);
    for (int x = 0; x < w; ++x) {
      const int base = x0[static_cast<std::size_t>(x)], fx = wx[static_cast<std::size_t>(x)];
      for (int c = 0; c < ch; ++c) {
        const int a = row[static_cast<std::size_t>(base + c)], b = row[static_cast<std::size_t>(base + ch + c)];
        out[x * ch + c] = static_cast<uint8_t>((a * (kOne - fx) + b * fx + (1 << (2 * kFracBits - 1))) >> (2 * kFracBits));
      }
    }
  }
}

}  // namespace

RenderParams RenderParams::fromConfig(const core::ConfigNode& r) {
  r.checkOnlyKeys({"style", "contrast", "background_grey", "background_variation_grey",
                   "vessel_filled_grey", "vessel_faint_grey", "wire_grey", "tip_grey",
                   "wire_width_mm", "tip_width_mm", "tip_marker_mm", "vessel_edge_mm", "noise_sd_grey",
                   "exposure_s", "motion_blur_max_px", "breathing", "distractors",
                   "tip_box_mm", "tip_box_min_px"});
  RenderParams p;
  const std::string style = r.get<std::string>("style");
  if (style == "fluoroscopy") p.style = RenderStyle::kFluoroscopy;
  else if (style == "camera") p.style = RenderStyle::kCamera;
  else r.fail("style", "must be fluoroscopy or camera, not '" + style + "'");
  const std::string contrast = r.get<std::string>("contrast");
  if (contrast == "filled") p.contrast = VesselContrast::kFilled;
  else if (contrast == "faint") p.contrast = VesselContrast::kFaint;
  else if (contrast == "none") p.contrast = VesselContrast::kNone;
  else r.fail("contrast", "must be filled, faint or none, not '" + contrast + "'");
  p.background_grey = r.getInRange("background_grey", 0, 255);
  p.background_variation_grey = r.getInRange("background_variation_grey", 0, 100);
  p.vessel_filled_grey = r.getInRange("vessel_filled_grey", 0, 255);
  p.vessel_faint_grey = r.getInRange("vessel_faint_grey", 0, 255);
  p.wire_grey = r.getInRange("wire_grey", 0, 255);
  p.tip_grey = r.getInRange("tip_grey", 0, 255);
  p.wire_width_mm = r.getInRange("wire_width_mm", 0.05, 5);
  p.tip_width_mm = r.getInRange("tip_width_mm", 0.05, 5);
  p.tip_marker_mm = r.getInRange("tip_marker_mm", 0.1, 30);
  p.vessel_edge_mm = r.getInRange("vessel_edge_mm", 0, 5);
  p.noise_sd_grey = r.getInRange("noise_sd_grey", 0, 60);
  p.exposure_s = r.getInRange("exposure_s", 0, 0.5);
  p.motion_blur_max_px = r.getInRange("motion_blur_max_px", 0, 200);
  const auto b = r.section("breathing");
  b.checkOnlyKeys({"period_s", "amplitude_mm", "scale"});
  p.breathing_period_s = b.getInRange("period_s", 0.1, 60);
  p.breathing_amplitude_mm = readVec(b, "amplitude_mm");
  if (p.breathing_amplitude_mm.norm() > 50)
    b.fail("amplitude_mm", "more than 50 mm of breathing motion is a typo");
  p.breathing_scale = b.getInRange("scale", 0, 0.2);
  if (r.has("distractors")) {
    const auto list = r.child("distractors");
    if (!list.yaml().IsSequence()) r.fail("distractors", "must be a list");
    for (std::size_t i = 0; i < list.yaml().size(); ++i) {
      const core::ConfigNode d(list.yaml()[i], r.file(), list.path() + "[" + std::to_string(i) + "]");
      if (!d.yaml().IsMap()) d.fail("kind", "a distractor must be a map");
      d.checkOnlyKeys({"kind", "position_mm", "angle_deg", "length_mm"});
      Distractor dd;
      const std::string kind = d.get<std::string>("kind");
      if (kind == "clip") dd.kind = Distractor::Kind::kClip;
      else if (kind == "lead_wire") dd.kind = Distractor::Kind::kLeadWire;
      else d.fail("kind", "must be clip or lead_wire, not '" + kind + "'");
      dd.position_mm = readVec(d, "position_mm");
      dd.angle_deg = d.getInRange("angle_deg", -360, 360);
      dd.length_mm = d.getInRange("length_mm", 1, 500);
      p.distractors.push_back(dd);
    }
  }
  p.tip_box_mm = r.getInRange("tip_box_mm", 0.5, 50);
  p.tip_box_min_px = r.getInRange("tip_box_min_px", 2, 200);
  return p;
}

Renderer::Renderer(const VesselPhantom& phantom, RenderParams params, int width_px, int height_px,
                   uint64_t seed)
    : phantom_(phantom), params_(std::move(params)), mapping_(phantom.mappingFor(width_px, height_px)),
      rng_(seed ^ 0x5eedf00dULL), seed_(seed) {
  drawBackground(seed, params_.contrast, background_);
  cv::Mat field(height_px + kNoiseMargin, width_px + kNoiseMargin, CV_32F);
  cv::RNG cvrng(seed * 2654435761ULL + 1);
  cvrng.fill(field, cv::RNG::NORMAL, 0.0, kNoiseScale);
  field.convertTo(noise_field_, CV_8S);  // saturates at +-127
  const double sd = params_.style == RenderStyle::kCamera ? 0.5 * params_.noise_sd_grey
                                                          : params_.noise_sd_grey;
  for (int g = 0; g < 256; ++g)  // quantum noise: sd grows with the square root of the signal
    noise_lut_[g] = static_cast<int>(std::lround(sd * std::sqrt(std::max(g, 1) / 128.0) * 256.0 / kNoiseScale));
}

void Renderer::drawBackground(uint64_t seed, VesselContrast contrast, cv::Mat& bg_out) const {
  const int w = mapping_.width_px, h = mapping_.height_px;
  const double mmpp = mapping_.mm_per_px;
  cv::RNG rng(seed + 17);
  cv::Mat cells(kShadingCells, kShadingCells, CV_32F);
  rng.fill(cells, cv::RNG::UNIFORM, -1.0, 1.0);
  cv::Mat shading;
  cv::resize(cells, shading, cv::Size(w, h), 0, 0, cv::INTER_CUBIC);

  // Lumen (and, for the camera, wall) masks.
  cv::Mat lumen = cv::Mat::zeros(h, w, CV_8U), wall = cv::Mat::zeros(h, w, CV_8U);
  auto draw_tree = [&](cv::Mat& mask, double extra_mm) {
    for (const auto& seg : phantom_.segments()) {
      std::vector<cv::Point> pts;
      for (const Vec2& p : seg.centreline.points()) pts.push_back(toCv(mapping_.toPx(p)));
      cv::polylines(mask, pts, false, cv::Scalar(255), thicknessPx(2 * (seg.radius_mm + extra_mm), mmpp),
                    cv::LINE_AA, kDrawShift);
    }
    for (const auto& a : phantom_.aneurysms())
      cv::circle(mask, toCv(mapping_.toPx(a.dome_centre_mm)),
                 static_cast<int>(std::lround((a.dome_radius_mm + extra_mm) / mmpp * kDrawScale)),
                 cv::Scalar(255), cv::FILLED, cv::LINE_AA, kDrawShift);
  };
  draw_tree(lumen, 0.0);
  const double edge_px = params_.vessel_edge_mm / mmpp;
  if (edge_px > 0.3) cv::GaussianBlur(lumen, lumen, cv::Size(0, 0), edge_px);

  if (params_.style == RenderStyle::kFluoroscopy) {
    cv::Mat bg(h, w, CV_32F);
    const double vessel = contrast == VesselContrast::kFilled ? params_.vessel_filled_grey
                          : contrast == VesselContrast::kFaint ? params_.vessel_faint_grey
                                                               : params_.background_grey;
    // Without contrast the lumen is soft tissue like the rest: it takes the background's shading.
    const double vessel_shading = contrast == VesselContrast::kNone ? 1.0 : 0.4;
    for (int y = 0; y < h; ++y) {
      const float* sh = shading.ptr<float>(y);
      const uint8_t* m = lumen.ptr<uint8_t>(y);
      float* out = bg.ptr<float>(y);
      const double vy = (y - 0.5 * h) / h;
      for (int x = 0; x < w; ++x) {
        const double vx = (x - 0.5 * w) / w;
        const double vignette = 1.0 - 0.25 * (vx * vx + vy * vy);  // darker towards the corners
        const double base = (params_.background_grey + params_.background_variation_grey * sh[x]) * vignette;
        const double lum = (vessel + vessel_shading * params_.background_variation_grey * sh[x]) * vignette;
        const double a = m[x] / 255.0;
        out[x] = static_cast<float>(base * (1 - a) + lum * a);
      }
    }
    bg.convertTo(bg_out, CV_8U);
  } else {
    draw_tree(wall, kCameraWallMm);
    if (edge_px > 0.3) cv::GaussianBlur(wall, wall, cv::Size(0, 0), 0.5 * edge_px);
    // The camera sees the silicone walls whatever the lumen holds; "none" is clear water, as faint.
    const cv::Scalar lum = contrast == VesselContrast::kFilled ? kCameraLumenFilled : kCameraLumenFaint;
    bg_out.create(h, w, CV_8UC3);
    for (int y = 0; y < h; ++y) {
      const float* sh = shading.ptr<float>(y);
      const uint8_t* ml = lumen.ptr<uint8_t>(y);
      const uint8_t* mw = wall.ptr<uint8_t>(y);
      cv::Vec3b* out = bg_out.ptr<cv::Vec3b>(y);
      for (int x = 0; x < w; ++x) {
        const double al = ml[x] / 255.0, aw = mw[x] / 255.0;
        const double shade = 0.5 * params_.background_variation_grey * sh[x];
        for (int c = 0; c < 3; ++c) {
          double v = kCameraTable[c] + shade;
          v = v * (1 - aw) + kCameraWall[c] * aw;
          v = v * (1 - al) + (lum[c] + 0.3 * shade) * al;
          out[x][c] = cv::saturate_cast<uint8_t>(v);
        }
      }
    }
  }

  // Distractors: radiopaque things that are not the tip.
  const bool camera = params_.style == RenderStyle::kCamera;
  for (const Distractor& d : params_.distractors) {
    const double a = d.angle_deg * kPi / 180.0;
    const Vec2 dir(std::cos(a), std::sin(a));
    if (d.kind == Distractor::Kind::kClip) {
      // A haemostatic clip: two legs in a narrow V, metal (darker than the wire).
      const Vec2 base = d.position_mm - 0.5 * d.length_mm * dir;
      for (double spread : {-0.12, 0.12}) {
        const Vec2 leg(std::cos(a + spread), std::sin(a + spread));
        cv::line(bg_out, toCv(mapping_.toPx(base)), toCv(mapping_.toPx(base + d.length_mm * leg)),
                 grey(camera ? 60 : std::max(0.0, params_.tip_grey - 15)),
                 thicknessPx(0.6, mmpp), cv::LINE_AA, kDrawShift);
      }
    } else {
      // A pacemaker-like lead wire: a gently curving wire whose end has a tip-like electrode.
      std::vector<cv::Point> pts;
      const int n = 40;
      for (int i = 0; i <= n; ++i) {
        const double s = d.length_mm * i / n;
        const double turn = a + 0.5 * (s / d.length_mm);  // about 30 deg over its length
        pts.push_back(toCv(mapping_.toPx(d.position_mm + s * Vec2(std::cos(turn), std::sin(turn)))));
      }
      cv::polylines(bg_out, pts, false, grey(camera ? 45 : params_.wire_grey),
                    thicknessPx(params_.wire_width_mm, mmpp), cv::LINE_AA, kDrawShift);
      const Vec2 electrode = d.position_mm + std::min(3.0, d.length_mm) * dir;
      cv::line(bg_out, toCv(mapping_.toPx(d.position_mm)), toCv(mapping_.toPx(electrode)),
               grey(camera ? 30 : params_.tip_grey), thicknessPx(params_.tip_width_mm, mmpp), cv::LINE_AA,
               kDrawShift);
    }
  }
}

cv::Matx23d Renderer::breathing(double t) const {
  const double phase = std::sin(2.0 * kPi * t / params_.breathing_period_s);
  const double s = 1.0 + params_.breathing_scale * phase;
  const Vec2 d = params_.breathing_amplitude_mm * phase / mapping_.mm_per_px;
  const Vec2 c(0.5 * mapping_.width_px, 0.5 * mapping_.height_px);
  const Vec2 t0 = (1.0 - s) * c + d;  // p' = s p + t0, in our pixel-corner coordinates
  return cv::Matx23d(s, 0, t0.x(), 0, s, t0.y());
}

Vec2 Renderer::toFramePx(const Vec2& mm, double t) const {
  const cv::Matx23d a = breathing(t);
  const Vec2 p = mapping_.toPx(mm);
  return Vec2(a(0, 0) * p.x() + a(0, 2), a(1, 1) * p.y() + a(1, 2));
}

void Renderer::addNoise(cv::Mat& out) {
  const int w = out.cols, h = out.rows, ch = out.channels();
  std::uniform_int_distribution<int> off(0, kNoiseMargin - 1);
  const int ox = off(rng_), oy = off(rng_);
  for (int y = 0; y < h; ++y) {
    uint8_t* row = out.ptr<uint8_t>(y);
    const int8_t* n = noise_field_.ptr<int8_t>(y + oy) + ox;
    for (int x = 0; x < w; ++x) {
      for (int c = 0; c < ch; ++c) {
        uint8_t& v = row[x * ch + c];
        const int delta = (noise_lut_[v] * n[x] + 128) >> 8;
        v = cv::saturate_cast<uint8_t>(v + delta);
      }
    }
  }
}

RenderTruth Renderer::render(const WireShape& wire, double t, const Vec2& tip_velocity_px_s, cv::Mat& out) {
  return renderOn(background_, wire, t, tip_velocity_px_s, out);
}

RenderTruth Renderer::renderRoadmap(const WireShape& wire, double t, cv::Mat& out) {
  if (roadmap_background_.empty()) drawBackground(seed_, VesselContrast::kFilled, roadmap_background_);
  return renderOn(roadmap_background_, wire, t, Vec2::Zero(), out);
}

RenderTruth Renderer::renderOn(const cv::Mat& background, const WireShape& wire, double t,
                               const Vec2& tip_velocity_px_s, cv::Mat& out) {
  if (wire.tip_mm.size() < 2) throw SimError("renderer: the wire shape has no tip");
  out.create(mapping_.height_px, mapping_.width_px, cvType());
  const cv::Matx23d a = breathing(t);
  const bool moving = std::abs(a(0, 0) - 1.0) > 1e-12 || std::abs(a(0, 2)) > 1e-9 || std::abs(a(1, 2)) > 1e-9;
  if (moving) {
    warpScaleTranslate(background, out, a(0, 0), a(0, 2), a(1, 2));
  } else {
    background.copyTo(out);
  }
  auto frame_px = [&](const Vec2& mm) {
    const Vec2 p = mapping_.toPx(mm);
    return Vec2(a(0, 0) * p.x() + a(0, 2), a(1, 1) * p.y() + a(1, 2));
  };
  const bool camera = params_.style == RenderStyle::kCamera;
  const double mmpp = mapping_.mm_per_px / a(0, 0);
  // The J tip in frame px, split where the marker coil begins (marker_mm back from the end).
  std::vector<Vec2> tip_px;
  for (const Vec2& p : wire.tip_mm) tip_px.push_back(frame_px(p));
  const double marker_px = params_.tip_marker_mm / mmpp;
  std::vector<Vec2> marker{tip_px.back()};
  std::vector<Vec2> hook_rest;
  double along = 0.0;
  Vec2 marker_centre = tip_px.back();
  bool centre_found = false;
  for (std::size_t i = tip_px.size() - 1; i > 0; --i) {
    const Vec2 a = tip_px[i], b = tip_px[i - 1];
    const double len = (b - a).norm();
    if (!centre_found && along + len >= 0.5 * marker_px) {
      marker_centre = a + (b - a) * ((0.5 * marker_px - along) / std::max(len, 1e-12));
      centre_found = true;
    }
    if (along + len >= marker_px) {
      const Vec2 cut = a + (b - a) * ((marker_px - along) / std::max(len, 1e-12));
      marker.push_back(cut);
      hook_rest.push_back(cut);
      for (std::size_t j = i; j-- > 0;) hook_rest.push_back(tip_px[j]);
      along = marker_px;
      break;
    }
    along += len;
    marker.push_back(b);
  }
  if (!centre_found) marker_centre = marker.back();  // a wire shorter than its marker
  std::vector<cv::Point> body;
  for (const Vec2& p : wire.body_mm) body.push_back(toCv(frame_px(p)));
  for (auto it = hook_rest.rbegin(); it != hook_rest.rend(); ++it) body.push_back(toCv(*it));
  std::vector<cv::Point> marker_cv;
  for (const Vec2& p : marker) marker_cv.push_back(toCv(p));
  cv::polylines(out, body, false, grey(camera ? 0.5 * params_.wire_grey : params_.wire_grey),
                thicknessPx(params_.wire_width_mm, mmpp), cv::LINE_AA, kDrawShift);
  cv::polylines(out, marker_cv, false, grey(camera ? 0.5 * params_.tip_grey : params_.tip_grey),
                thicknessPx(params_.tip_width_mm, mmpp), cv::LINE_AA, kDrawShift);

  RenderTruth truth;
  truth.end_px = tip_px.back();
  truth.tip_px = marker_centre;
  const Vec2 d = tip_px.back() - tip_px[tip_px.size() - 2];
  truth.tip_heading_deg = std::atan2(d.y(), d.x()) * 180.0 / kPi;
  truth.tip_visible = mapping_.inside(truth.tip_px);
  // The box holds the whole marker with its rounded ends, whatever tip_box_mm says.
  const double marker_extent_px = marker_px + params_.tip_width_mm / mmpp + 2.0;
  const double side = std::max({params_.tip_box_min_px, params_.tip_box_mm / mmpp, marker_extent_px});
  truth.tip_box_px = cv::Rect2d(truth.tip_px.x() - 0.5 * side, truth.tip_px.y() - 0.5 * side, side, side);

  // Motion blur of the moving tip (the body slides along itself, so its blur does not show).
  const Vec2 tip_motion_px = tip_velocity_px_s * params_.exposure_s;
  const double blur_px = std::min(params_.motion_blur_max_px, tip_motion_px.norm());
  if (blur_px >= 1.5 && truth.tip_visible) {
    const int k = static_cast<int>(std::ceil(blur_px)) | 1;
    cv::Mat kernel = cv::Mat::zeros(k, k, CV_32F);
    const Vec2 dir = tip_motion_px.normalized() * 0.5 * (k - 1);
    const Vec2 c(0.5 * (k - 1), 0.5 * (k - 1));
    cv::line(kernel, cv::Point(static_cast<int>(std::lround(c.x() - dir.x())), static_cast<int>(std::lround(c.y() - dir.y()))),
             cv::Point(static_cast<int>(std::lround(c.x() + dir.x())), static_cast<int>(std::lround(c.y() + dir.y()))),
             cv::Scalar(1.0), 1, cv::LINE_AA);
    kernel /= cv::sum(kernel)[0];
    const double reach = params_.tip_width_mm / mmpp + params_.tip_box_mm / mmpp + k;
    cv::Rect roi(static_cast<int>(truth.tip_px.x() - reach), static_cast<int>(truth.tip_px.y() - reach),
                 static_cast<int>(2 * reach) + 1, static_cast<int>(2 * reach) + 1);
    roi &= cv::Rect(0, 0, out.cols, out.rows);
    if (roi.area() > 0) {
      const cv::Mat src = out(roi).clone();
      cv::filter2D(src, out(roi), -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REPLICATE);
    }
  }
  if (params_.noise_sd_grey > 0) addNoise(out);
  return truth;
}

}  // namespace endoservo::sim
