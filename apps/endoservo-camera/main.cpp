// endoservo-camera: the frame source of the control terminal. Reads frames from an image
// folder (a sequence folder with img/, or a folder of images), a video file, a DICOM cine run,
// a V4L2 camera or the synthetic sequence generator, and publishes them as frame_t messages on
// the frame channel at a fixed rate paced against the monotonic clock: camera.rate_fps, or a
// DICOM run's own frame time. Every frame carries camera.pixel_spacing_mm (0 = unknown), or a
// DICOM run's spacing from its tags.
//
//   endoservo-camera --images ../shared/data/otb_crossing --set camera.rate_fps=30
//   endoservo-camera --dicom run.dcm
//   endoservo-camera --v4l2 /dev/video0 --set camera.encoding=jpeg
//   endoservo-camera --synthetic 320x240 --count 90 --tracker-init truth --publish-truth
//
// Exit status: 0 at the end of the input or on SIGINT/SIGTERM, 1 on an error (named), 2 for a
// bad command line.
#include <CLI/CLI.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/dicom/cine_reader.hpp"
#include "endoservo/evaluation/dicom_source.hpp"
#include "endoservo/lcm_convert/lcm_convert.hpp"
#include "endoservo/evaluation/box_io.hpp"
#include "endoservo/evaluation/errors.hpp"
#include "endoservo/evaluation/sequence.hpp"
#include "endoservo/evaluation/synthetic.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/config.hpp"
#include "endoservo/messaging/frame_codec.hpp"

namespace {

namespace fs = std::filesystem;
namespace ev = endoservo::evaluation;
namespace msg = endoservo::messaging;
using endoservo::core::ConfigDocument;

std::atomic<bool> g_stop{false};
void onSignal(int) { g_stop = true; }

/// Frames from a V4L2 camera through OpenCV's V4L2 backend. The camera paces itself; the
/// requested rate is asked of the driver, and the publishing loop paces on top of it.
class V4l2Source : public ev::FrameSource {
 public:
  V4l2Source(const std::string& device, double rate_fps) : device_(device) {
    if (!capture_.open(device, cv::CAP_V4L2))
      throw ev::MissingInput(device, 0, "cannot open as a V4L2 camera");
    capture_.set(cv::CAP_PROP_FPS, rate_fps);
  }
  bool next(cv::Mat& frame) override {
    if (!capture_.read(frame) || frame.empty())
      throw ev::UnreadableFrame(device_, 0, "camera stopped delivering frames");
    ++count_;
    return true;
  }
  int frameCount() const override { return -1; }
  std::string currentName() const override { return device_ + " #" + std::to_string(count_); }

 private:
  std::string device_;
  cv::VideoCapture capture_;
  int count_ = 0;
};

/// Images of a folder: a sequence folder (img/) or the image files directly inside it.
std::vector<fs::path> imageFiles(const fs::path& folder) {
  if (ev::isSequenceFolder(folder))
    return ev::openSequenceFolder(folder, ev::BoxOrigin::kOneBased, ev::GroundTruth::kOptional)
        .frame_files;
  if (!fs::is_directory(folder)) throw ev::MissingInput(folder.string(), 0, "not a folder");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(folder))
    if (e.is_regular_file() && ev::isFrameFile(e.path())) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  if (files.empty()) throw ev::MissingInput(folder.string(), 0, "holds no image files");
  return files;
}

/// A DICOM run is published at its own frame time, and its spacing goes into the frames
/// unless camera.pixel_spacing_mm (> 0, a calibration of this set-up) overrides it.
void dicomTiming(const endoservo::dicom::CineReader& run, double& rate_fps, double& pixel_spacing_mm) {
  const auto& info = run.info();
  if (info.frame_time_ms <= 0.0) {
    throw endoservo::dicom::MissingTag(info.file,
                                       "no frame time: none of FrameTime (0018,1063), FrameTimeVector "
                                       "(0018,1065), CineRate (0018,0040), RecommendedDisplayFrameRate (0008,2144)");
  }
  rate_fps = 1000.0 / info.frame_time_ms;
  spdlog::info("{}: {} {} frames of {}x{}, frame time {:.3f} ms ({}), {:.2f} fps; grey: {}", info.file,
               info.modality, info.frame_count, info.columns, info.rows, info.frame_time_ms,
               info.frame_time_source, rate_fps, info.grey_mapping);
  if (pixel_spacing_mm > 0.0) {
    spdlog::warn("{}: camera.pixel_spacing_mm {} mm used instead of the run's ({})", info.file,
                 pixel_spacing_mm, info.spacing_text);
    return;
  }
  pixel_spacing_mm = info.pixel_spacing_mm;
  spdlog::info("{}: pixel spacing {} mm from {}", info.file, pixel_spacing_mm, info.spacing_text);
}

struct Options {
  std::string images, video, dicom, v4l2, synthetic;
  std::string config = endoservo::core::defaultConfigPath("messaging.yaml");
  std::vector<std::string> overrides;
  int count = 0;
  std::string source_name;
  std::string tracker_init;
  bool publish_truth = false;
  uint32_t seed = 1;
  std::string log_level = "info";
};

int run(const Options& o) {
  ConfigDocument doc = ConfigDocument::load(o.config);
  endoservo::core::applyOverrides({&doc}, o.overrides);
  const auto mcfg = msg::MessagingConfig::fromConfig(doc.section("messaging"));
  const auto cam = doc.section("camera");
  cam.checkOnlyKeys({"rate_fps", "encoding", "jpeg_quality", "colour", "loop", "pixel_spacing_mm"});
  // 0.1 fps is a slideshow for debugging; 1000 fps exceeds any camera or fluoroscope.
  double rate_fps = cam.getInRange("rate_fps", 0.1, 1000.0);
  // 0 is unknown; 100 mm per px is far coarser than any image the tracker can use.
  double pixel_spacing_mm = cam.getInRange("pixel_spacing_mm", 0.0, 100.0);
  msg::FrameEncodeOptions enc;
  try {
    enc.encoding = msg::frameEncodingFromString(cam.get<std::string>("encoding"));
  } catch (const msg::InvalidMessage& e) {
    cam.fail("encoding", e.what());
  }
  enc.jpeg_quality = cam.getIntInRange("jpeg_quality", 1, 100);
  const std::string colour = cam.get<std::string>("colour");
  if (colour != "grey" && colour != "colour") cam.fail("colour", "expected grey or colour");
  const bool loop = cam.get<bool>("loop");

  std::unique_ptr<ev::FrameSource> source;
  std::optional<ev::SyntheticSequence> synthetic;
  std::string source_name = o.source_name;
  std::shared_ptr<const endoservo::dicom::CineReader> dicom_run;
  if (!o.dicom.empty()) {
    dicom_run = std::make_shared<const endoservo::dicom::CineReader>(o.dicom);
    dicomTiming(*dicom_run, rate_fps, pixel_spacing_mm);
  }
  auto reopen = [&]() {
    if (!o.images.empty()) {
      source = std::make_unique<ev::ImageFilesSource>(imageFiles(o.images));
      if (source_name.empty()) source_name = fs::path(o.images).filename().string();
    } else if (!o.video.empty()) {
      source = std::make_unique<ev::VideoFileSource>(o.video);
      if (source_name.empty()) source_name = fs::path(o.video).filename().string();
    } else if (dicom_run) {
      source = std::make_unique<ev::DicomFileSource>(dicom_run);
      if (source_name.empty()) source_name = fs::path(o.dicom).filename().string();
    } else if (!o.v4l2.empty()) {
      source = std::make_unique<V4l2Source>(o.v4l2, rate_fps);
      if (source_name.empty()) source_name = o.v4l2;
    } else {
      if (!synthetic) {
        ev::SyntheticParams p;
        if (std::sscanf(o.synthetic.c_str(), "%dx%d", &p.width_px, &p.height_px) != 2)
          throw std::invalid_argument("--synthetic '" + o.synthetic + "': expected WIDTHxHEIGHT");
        p.frame_count = o.count > 0 ? o.count : 300;
        p.period_frames = p.frame_count;
        p.colour = colour == "colour";
        p.seed = o.seed;
        synthetic.emplace(p);
      }
      source = std::make_unique<ev::SyntheticFrames>(*synthetic);
      if (source_name.empty()) source_name = "synthetic " + o.synthetic;
    }
  };
  reopen();
  if (!o.tracker_init.empty() && o.tracker_init == "truth" && !synthetic)
    throw std::invalid_argument("--tracker-init truth needs --synthetic (only it knows the truth)");
  if (o.publish_truth && !synthetic)
    throw std::invalid_argument("--publish-truth needs --synthetic");

  std::optional<endoservo::tracking::Box> init_box;  // checked before anything is published
  if (o.tracker_init == "truth")
    init_box = synthetic->truthAt(0);
  else if (!o.tracker_init.empty())
    init_box = ev::parseBoxLine(o.tracker_init, ev::BoxOrigin::kZeroBased, "--tracker-init", 1);

  msg::Bus bus(mcfg.lcm_url);
  spdlog::info("publishing {} on {} ('{}') at {} fps, {} {}", source_name, mcfg.channels.frame,
               bus.url(), rate_fps, colour, enc.encoding == msg::FrameEncoding::kRaw ? "raw" : "jpeg");

  const auto period_us = static_cast<int64_t>(1e6 / rate_fps);
  int64_t start = 0;  // the first frame's publish time: the schedule starts there
  endoservo::core::RateLimitedCounter late_reports;
  cv::Mat image, converted;
  endoservo_lcm::frame_t frame;
  int64_t sequence = 0;
  int late = 0;
  while (!g_stop && (o.count == 0 || sequence < o.count)) {
    if (!source->next(image)) {
      if (!loop) break;
      reopen();
      if (!source->next(image)) break;
    }
    const cv::Mat* out = &image;
    if (colour == "grey" && image.channels() != 1) {
      cv::cvtColor(image, converted, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
      out = &converted;
    } else if (colour == "colour" && image.channels() == 1) {
      cv::cvtColor(image, converted, cv::COLOR_GRAY2BGR);
      out = &converted;
    }
    // Real-time pacing: frame i leaves at start + i * period (no drift); a frame that is late
    // (slow disk, slow decode) goes at once and is counted.
    const int64_t now = endoservo::core::monotonicUtime();
    if (sequence == 0) start = now;
    const int64_t deadline = start + sequence * period_us;
    if (now > deadline + period_us) {
      ++late;
      if (const uint64_t n = late_reports.countAndCheck(now))
        spdlog::warn("{} frame(s) more than one period late (reading {} is too slow for {} fps)",
                     n, source->currentName(), rate_fps);
    } else {
      endoservo::core::sleepUntilMonotonic(deadline);
    }
    const int64_t utime = endoservo::core::wallUtime();
    msg::encodeFrame(*out, utime, sequence, source_name, enc, frame);
    frame.pixel_spacing_mm = pixel_spacing_mm;
    bus.publish(mcfg.channels.frame, frame);
    if (synthetic) {
      const endoservo::tracking::Box truth = synthetic->truthAt(static_cast<int>(sequence));
      if (o.publish_truth) {
        endoservo_lcm::tip_truth_t t{};
        t.utime = utime;
        t.frame_utime = utime;
        t.frame_sequence = sequence;
        t.tip_x_px = truth.cx;
        t.tip_y_px = truth.cy;
        t.visible = true;
        t.segment_id = -1;
        t.segment_name = "synthetic target centre";
        bus.publish(mcfg.channels.tip_truth, t);
      }
    }
    if (sequence == 0 && init_box) {
      // The operator's box on the first frame, as the display would send it.
      const endoservo::tracking::Box& box = *init_box;
      const endoservo_lcm::tracker_init_t init =
          endoservo::lcm_convert::toTrackerInit(box, endoservo::core::wallUtime(), utime, 0);
      bus.publish(mcfg.channels.tracker_init, init);
    }
    ++sequence;
  }
  const double seconds = static_cast<double>(endoservo::core::monotonicUtime() - start) / 1e6;
  spdlog::info("published {} frames in {:.2f} s ({:.1f} fps), {} late{}", sequence, seconds,
               seconds > 0 ? static_cast<double>(sequence) / seconds : 0.0, late,
               g_stop ? " (stopped by signal)" : "");
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Publishes frames on LCM (frame_t) from an image folder, a video, a DICOM cine run, "
               "a V4L2 camera or a synthetic sequence, paced in real time."};
  auto* g = app.add_option_group("source", "where the frames come from (exactly one)");
  g->add_option("--images", o.images, "a sequence folder (with img/) or a folder of images");
  g->add_option("--video", o.video, "a video file");
  g->add_option("--dicom", o.dicom, "a DICOM cine run (multi-frame XA or RF, uncompressed), at its frame time");
  g->add_option("--v4l2", o.v4l2, "a V4L2 camera device, e.g. /dev/video0");
  g->add_option("--synthetic", o.synthetic, "the synthetic sequence generator, WIDTHxHEIGHT");
  g->require_option(1);
  app.add_option("--count", o.count, "stop after this many frames (0 = the whole input)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--config", o.config, "messaging config file")->capture_default_str();
  app.add_option("--set", o.overrides, "override a config value: section.key=value (repeatable), "
                                       "e.g. camera.rate_fps=60, messaging.lcm_url=memq://");
  app.add_option("--source-name", o.source_name, "name put in frame_t.source");
  app.add_option("--tracker-init", o.tracker_init,
                 "after the first frame, publish a tracker_init with this box: x,y,w,h (0-based "
                 "px, top-left corner and size), or 'truth' with --synthetic");
  app.add_flag("--publish-truth", o.publish_truth,
               "with --synthetic: publish the target's true centre (tip_truth_t) per frame");
  app.add_option("--seed", o.seed, "with --synthetic: random seed of texture and noise");
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  try {
    endoservo::core::setupLogging("endoservo-camera", o.log_level);
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    return run(o);
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    return 1;
  }
}
