#include "endoservo/evaluation/synthetic.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "endoservo/evaluation/box_io.hpp"
#include "endoservo/evaluation/errors.hpp"

namespace fs = std::filesystem;

namespace endoservo::evaluation {

namespace {

constexpr double kPi = 3.14159265358979323846;
// Smallest frame that still has room for a target and its path.
constexpr int kMinFrameSidePx = 16;
// The target keeps this far from the border at its largest, so its box is always inside.
constexpr double kBorderMarginPx = 2.0;
// The background's blobs are about this large: big next to the target, so the target's own
// texture stands out, but enough of them that the background is not flat.
constexpr int kBackgroundCellPx = 32;
// The target's texture: a checker of dark and bright cells, drawn at this resolution and
// resampled to the target's size in every frame.
constexpr int kTextureSidePx = 64;
constexpr int kTextureCellPx = 8;

void check(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("SyntheticParams: " + what);
}

}  // namespace

SyntheticSequence::SyntheticSequence(const SyntheticParams& p) : params_(p) {
  check(p.width_px >= kMinFrameSidePx && p.height_px >= kMinFrameSidePx,
        "frame must be at least 16x16 px");
  check(p.frame_count > 0, "frame_count must be positive");
  check(p.period_frames > 0, "period_frames must be positive");
  check(p.scale_amplitude >= 0.0 && p.scale_amplitude < 1.0, "scale_amplitude must be in [0, 1)");
  check(p.noise_sigma >= 0.0, "noise_sigma must not be negative");
  check(p.max_speed_px_frame >= 0.0, "max_speed_px_frame must not be negative");
  const double largest_w = p.target_width_px * (1.0 + p.scale_amplitude);
  const double largest_h = p.target_height_px * (1.0 + p.scale_amplitude);
  check(p.target_width_px >= 1.0 && p.target_height_px >= 1.0, "target must be at least 1x1 px");
  check(largest_w + 2 * kBorderMarginPx <= p.width_px &&
            largest_h + 2 * kBorderMarginPx <= p.height_px,
        "target at its largest does not fit the frame");

  // The path x = A sin(2 pi t), y = (A / 2) sin(4 pi t) has both velocity components peak at
  // A 2 pi / P at t = 0, so its fastest speed is sqrt(2) A 2 pi / P.
  const double a_for_speed = p.max_speed_px_frame * p.period_frames / (2.0 * kPi * std::sqrt(2.0));
  const double room_x = 0.5 * p.width_px - 0.5 * largest_w - kBorderMarginPx;
  const double room_y = 0.5 * p.height_px - 0.5 * largest_h - kBorderMarginPx;
  path_half_width_px_ = std::max(0.0, std::min({a_for_speed, room_x, 2.0 * room_y}));
  path_half_height_px_ = 0.5 * path_half_width_px_;

  cv::RNG rng(p.seed);
  const int channels = p.colour ? 3 : 1;
  // Background: smooth blobs (random levels on a coarse grid, interpolated), bluish grey in
  // colour, mid grey in grey, so the target's dark and bright texture differs from it.
  const int cells_x = std::max(2, p.width_px / kBackgroundCellPx);
  const int cells_y = std::max(2, p.height_px / kBackgroundCellPx);
  cv::Mat coarse(cells_y, cells_x, CV_8UC(channels));
  const int lo[3] = {channels == 1 ? 85 : 120, 90, 60};   // B (or grey), G, R lower levels
  const int hi[3] = {channels == 1 ? 165 : 185, 150, 115};
  for (int y = 0; y < cells_y; ++y) {
    for (int x = 0; x < cells_x; ++x) {
      for (int c = 0; c < channels; ++c) {
        coarse.ptr<uint8_t>(y)[x * channels + c] = static_cast<uint8_t>(rng.uniform(lo[c], hi[c]));
      }
    }
  }
  cv::resize(coarse, background_, cv::Size(p.width_px, p.height_px), 0, 0, cv::INTER_CUBIC);

  // Target: a checker of dark and bright cells with random levels (grey), or red and yellow
  // cells (colour).
  texture_.create(kTextureSidePx, kTextureSidePx, CV_8UC(channels));
  for (int cy = 0; cy < kTextureSidePx / kTextureCellPx; ++cy) {
    for (int cx = 0; cx < kTextureSidePx / kTextureCellPx; ++cx) {
      const bool bright = ((cx + cy) % 2 == 0) != (rng.uniform(0, 5) == 0);
      cv::Scalar level;
      if (channels == 1) {
        level = bright ? cv::Scalar(rng.uniform(190, 235)) : cv::Scalar(rng.uniform(20, 55));
      } else {
        level = bright ? cv::Scalar(rng.uniform(20, 60), rng.uniform(190, 230), rng.uniform(210, 250))
                       : cv::Scalar(rng.uniform(20, 50), rng.uniform(20, 60), rng.uniform(170, 220));
      }
      texture_(cv::Rect(cx * kTextureCellPx, cy * kTextureCellPx, kTextureCellPx, kTextureCellPx))
          .setTo(level);
    }
  }
}

tracking::Box SyntheticSequence::truthAt(int i) const {
  const SyntheticParams& p = params_;
  const double t = static_cast<double>(i) / p.period_frames;
  const double scale = 1.0 + p.scale_amplitude * std::sin(2.0 * kPi * t);
  const double cx = 0.5 * p.width_px + path_half_width_px_ * std::sin(2.0 * kPi * t);
  const double cy = 0.5 * p.height_px + path_half_height_px_ * std::sin(4.0 * kPi * t);
  const double w = std::max(1.0, std::round(p.target_width_px * scale));
  const double h = std::max(1.0, std::round(p.target_height_px * scale));
  const double x0 = std::clamp(std::round(cx - 0.5 * w), 0.0, p.width_px - w);
  const double y0 = std::clamp(std::round(cy - 0.5 * h), 0.0, p.height_px - h);
  return tracking::Box::fromCorner(x0, y0, w, h);
}

void SyntheticSequence::render(int i, cv::Mat& frame) const {
  background_.copyTo(frame);
  const tracking::Box box = truthAt(i);
  const cv::Rect roi(static_cast<int>(box.left()), static_cast<int>(box.top()),
                     static_cast<int>(box.width), static_cast<int>(box.height));
  cv::Mat patch = frame(roi);
  cv::resize(texture_, patch, roi.size(), 0, 0, cv::INTER_AREA);
  if (params_.noise_sigma > 0.0) {
    // Noise differs per frame but is reproducible: seeded by the sequence seed and the index.
    cv::RNG rng(static_cast<uint64_t>(params_.seed) * 1000003u + static_cast<uint64_t>(i));
    cv::Mat noise(frame.size(), CV_16SC(frame.channels()));
    rng.fill(noise, cv::RNG::NORMAL, 0.0, params_.noise_sigma);
    cv::Mat sum;
    frame.convertTo(sum, CV_16S);
    sum += noise;
    sum.convertTo(frame, CV_8U);  // saturating
  }
}

bool SyntheticFrames::next(cv::Mat& frame) {
  if (next_index_ >= sequence_.frameCount()) return false;
  sequence_.render(next_index_++, frame);
  return true;
}

std::string SyntheticFrames::currentName() const {
  return "synthetic frame " + std::to_string(std::max(next_index_, 1));
}

void writeSequenceFolder(const SyntheticSequence& sequence, const fs::path& folder) {
  std::error_code ec;
  fs::create_directories(folder / "img", ec);
  if (ec) throw WriteError((folder / "img").string(), 0, "cannot create folder: " + ec.message());
  std::vector<tracking::Box> truth;
  cv::Mat frame;
  const int digits = std::max(4, static_cast<int>(std::to_string(sequence.frameCount()).size()));
  for (int i = 0; i < sequence.frameCount(); ++i) {
    sequence.render(i, frame);
    std::string number = std::to_string(i + 1);
    number.insert(0, static_cast<size_t>(digits) - std::min(number.size(), static_cast<size_t>(digits)), '0');
    const fs::path file = folder / "img" / (number + ".png");
    if (!cv::imwrite(file.string(), frame)) throw WriteError(file.string(), 0, "cannot write frame");
    truth.push_back(sequence.truthAt(i));
  }
  writeBoxFile((folder / "groundtruth.txt").string(), truth, BoxOrigin::kOneBased);
}

}  // namespace endoservo::evaluation
