// endoservo-camera end to end, deterministic: it publishes a folder of PNG images into a log
// file (LCM's file:// provider), and the log holds every image, in order, pixel for pixel,
// with its sequence number; JPEG encoding stays close; a bad option value is refused.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "dicom_test_files.hpp"
#include "endoservo/messaging/bus.hpp"
#include "endoservo/messaging/frame_codec.hpp"

#ifndef ENDOSERVO_CAMERA_APP
#error "ENDOSERVO_CAMERA_APP (path of endoservo-camera) must be defined by CMake"
#endif

namespace endoservo::messaging {
namespace {

namespace fs = std::filesystem;

class CameraApp : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("camera_app_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "img");
    for (int i = 0; i < 6; ++i) {
      cv::Mat m(48, 64, CV_8UC1);
      cv::randu(m, 0, 256);
      images_.push_back(m);
      char name[32];
      std::snprintf(name, sizeof name, "%04d.png", i + 1);
      ASSERT_TRUE(cv::imwrite((dir_ / "img" / name).string(), m));
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  int runCamera(const std::string& extra, const std::string& source = "") {
    const std::string cmd = std::string(ENDOSERVO_CAMERA_APP) + " " +
                            (source.empty() ? "--images " + dir_.string() : source) +
                            " --set messaging.lcm_url=file://" + log().string() +
                            "?mode=w --set camera.rate_fps=200 --log-level warn " + extra;
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  std::vector<endoservo_lcm::frame_t> readLog() {
    Bus bus("file://" + log().string() + "?speed=0");
    std::vector<endoservo_lcm::frame_t> frames;
    bus.subscribe<endoservo_lcm::frame_t>(
        "FRAME", [&](const endoservo_lcm::frame_t& f, const ReceiveInfo&) { frames.push_back(f); });
    while (bus.handle(2000) == Bus::HandleResult::kHandled) {
    }
    return frames;
  }
  fs::path log() const { return dir_ / "frames.lcmlog"; }

  fs::path dir_;
  std::vector<cv::Mat> images_;
};

TEST_F(CameraApp, PublishesEveryImageInOrderPixelForPixel) {
  ASSERT_EQ(runCamera(""), 0);
  const auto frames = readLog();
  ASSERT_EQ(frames.size(), images_.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].sequence, static_cast<int64_t>(i));
    EXPECT_EQ(frames[i].encoding, endoservo_lcm::frame_t::ENCODING_RAW);
    EXPECT_EQ(cv::norm(decodeFrame(frames[i]).mat(), images_[i], cv::NORM_INF), 0.0) << i;
    if (i > 0) {
      EXPECT_GE(frames[i].utime, frames[i - 1].utime);
    }
  }
}

TEST_F(CameraApp, CountAndJpegEncodingAreApplied) {
  ASSERT_EQ(runCamera("--count 3 --set camera.encoding=jpeg --set camera.jpeg_quality=95"), 0);
  const auto frames = readLog();
  ASSERT_EQ(frames.size(), 3u);
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].encoding, endoservo_lcm::frame_t::ENCODING_JPEG);
    const cv::Mat d = decodeFrame(frames[i]).mat();
    ASSERT_EQ(d.size(), images_[i].size());
    // Random noise is JPEG's worst case; at quality 95 the mean error stays a few grey levels.
    EXPECT_LT(cv::norm(d, images_[i], cv::NORM_L1) / static_cast<double>(d.total()), 12.0);
  }
}

TEST_F(CameraApp, VideoFileFramesArePublishedInColourWhenAsked) {
  const fs::path video = dir_ / "clip.avi";
  {
    cv::VideoWriter writer(video.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0,
                           cv::Size(64, 48));
    ASSERT_TRUE(writer.isOpened()) << "OpenCV cannot write an MJPG AVI here";
    for (int i = 0; i < 5; ++i) {
      cv::Mat m(48, 64, CV_8UC3, cv::Scalar(40 * i, 100, 200 - 30 * i));
      writer.write(m);
    }
  }
  ASSERT_EQ(runCamera("--set camera.colour=colour", "--video " + video.string()), 0);
  const auto frames = readLog();
  ASSERT_EQ(frames.size(), 5u);
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(frames[i].format, endoservo_lcm::frame_t::FORMAT_BGR8);
    const cv::Mat d = decodeFrame(frames[i]).mat();
    const cv::Scalar mean = cv::mean(d);
    EXPECT_NEAR(mean[0], 40.0 * static_cast<double>(i), 8.0) << i;  // blue channel, as written
    EXPECT_NEAR(mean[2], 200.0 - 30.0 * static_cast<double>(i), 8.0) << i;
  }
}

TEST_F(CameraApp, FramesCarryTheConfiguredPixelSpacing) {
  ASSERT_EQ(runCamera("--count 2"), 0);
  for (const auto& f : readLog()) EXPECT_EQ(f.pixel_spacing_mm, 0.0) << "unknown by default";
  ASSERT_EQ(runCamera("--count 2 --set camera.pixel_spacing_mm=0.3"), 0);
  const auto frames = readLog();
  ASSERT_EQ(frames.size(), 2u);
  for (const auto& f : frames) EXPECT_EQ(f.pixel_spacing_mm, 0.3);
}

// A multi-frame XA run: every frame pixel for pixel, paced at the run's FrameTime (40 ms, not
// camera.rate_fps's 5 ms), each carrying the run's spacing at the patient.
TEST_F(CameraApp, DicomRunIsPublishedAtItsFrameTimeWithItsSpacing) {
  dicom::testing::CineFile cine;
  cine.frames = images_;
  cine.tags = {{0x0018, 0x1063, "DS", "40"}, {0x0018, 0x1164, "DS", "0.3\\0.3"}, {0x0018, 0x1110, "DS", "1000"},
               {0x0018, 0x1111, "DS", "800"}};
  const fs::path run = dir_ / "run.dcm";
  dicom::testing::writeCine(run, cine);
  ASSERT_EQ(runCamera("", "--dicom " + run.string()), 0);
  const auto frames = readLog();
  ASSERT_EQ(frames.size(), images_.size());
  for (size_t i = 0; i < frames.size(); ++i) {
    EXPECT_EQ(cv::norm(decodeFrame(frames[i]).mat(), images_[i], cv::NORM_INF), 0.0) << i;
    EXPECT_DOUBLE_EQ(frames[i].pixel_spacing_mm, 0.24) << i;  // 0.3 mm * 800 / 1000
    EXPECT_EQ(frames[i].source, "run.dcm");
  }
  // Paced at the run's frame time, not at camera.rate_fps: the run spans its frame times. Each
  // frame is stamped when it is published, after its encoding, and a loaded machine delays one
  // stamp by a few ms more than another; half a frame time of that still tells 40 ms pacing
  // (200 ms over the run) from 5 ms pacing (25 ms).
  const int64_t span_us = frames.back().utime - frames.front().utime;
  EXPECT_GE(span_us, static_cast<int64_t>(images_.size() - 1) * 40'000 - 20'000) << span_us;
}

TEST_F(CameraApp, DicomRunWithoutFrameTimeOrOfAnotherModalityIsRefused) {
  dicom::testing::CineFile cine;
  cine.frames = images_;
  cine.tags = {};
  dicom::testing::writeCine(dir_ / "untimed.dcm", cine);
  EXPECT_EQ(runCamera("", "--dicom " + (dir_ / "untimed.dcm").string()), 1);
  cine.tags = {{0x0018, 0x1063, "DS", "40"}};
  cine.modality = "MR";
  dicom::testing::writeCine(dir_ / "mr.dcm", cine);
  EXPECT_EQ(runCamera("", "--dicom " + (dir_ / "mr.dcm").string()), 1);
}

TEST_F(CameraApp, MisspeltEncodingIsAnError) {
  EXPECT_EQ(runCamera("--set camera.encoding=jpg"), 1);
}

}  // namespace
}  // namespace endoservo::messaging
