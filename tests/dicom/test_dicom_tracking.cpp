// A DICOM cine run is tracked exactly as the same frames in a sequence folder: each val_*
// sequence of ENDOSERVO_DATA_DIR (../shared/data) is written here as a multi-frame XA file
// (explicit VR little endian, 8-bit), tracked from both, and the boxes and figures compared.
// Fails plainly when the data folder is absent.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "dicom_test_files.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/evaluation/dicom_source.hpp"
#include "endoservo/evaluation/metrics.hpp"
#include "endoservo/evaluation/run.hpp"
#include "endoservo/evaluation/sequence.hpp"
#include "test_support.hpp"

namespace ev = endoservo::evaluation;
namespace fs = std::filesystem;
using endoservo::dicom::testing::CineFile;

namespace {

// The spacing written into the runs (mm per px at the detector, and the magnification that
// brings it to the patient): a C-arm's 0.3 mm detector pixels at 1.2x give 0.25 mm, so 1 mm
// is 4 px and precision@1mm differs from precision@5.
constexpr const char* kImagerSpacing = "0.3\\0.3";
constexpr const char* kMagnification = "1.2";
constexpr double kPatientSpacingMm = 0.25;

class DicomTracking : public ::testing::TestWithParam<const char*> {};

ev::Summary track(ev::FrameSource& frames, const ev::SequenceFolder& seq, double spacing_mm,
                  std::vector<endoservo::tracking::Box>& boxes) {
  const auto doc = endoservo::core::ConfigDocument::load(endoservo::core::defaultConfigPath("tracker.yaml"));
  const auto params = endoservo::tracking::TrackerParams::fromConfig(doc.section("tracker"));
  const ev::TrackedRun run = ev::trackFrames(frames, seq.ground_truth.front(), {seq.ground_truth_file.string(), 1}, params);
  boxes = run.boxes();
  return ev::summarise(ev::scoreFrames(boxes, seq.ground_truth), run.update_ms, spacing_mm);
}

}  // namespace

TEST_P(DicomTracking, SameFiguresAsTheFolder) {
  const fs::path data_dir = ENDOSERVO_DATA_DIR;
  ASSERT_TRUE(fs::is_directory(data_dir))
      << "ENDOSERVO_DATA_DIR=" << data_dir
      << " does not exist: these tests need the public tracking sequences (shared/data beside "
         "the source tree); configure with -DENDOSERVO_DATA_DIR=/path/to/shared/data";
  const auto seq = ev::openSequenceFolder(data_dir / GetParam(), ev::BoxOrigin::kZeroBased);
  CineFile cine;
  for (const auto& file : seq.frame_files) cine.frames.push_back(ev::readFrame(file));
  ASSERT_EQ(cine.frames.front().type(), CV_8UC1) << "val_* frames are grey";
  cine.tags = {{0x0018, 0x1063, "DS", "66.667"},
               {0x0018, 0x1164, "DS", kImagerSpacing},
               {0x0018, 0x1114, "DS", kMagnification}};
  ev::testing::TempFolder folder("dicom-track");
  const fs::path file = folder / (std::string(GetParam()) + ".dcm");
  endoservo::dicom::testing::writeCine(file, cine);

  const int64_t open_start = endoservo::core::monotonicUtime();
  auto run = std::make_shared<const endoservo::dicom::CineReader>(file);
  const double open_ms = static_cast<double>(endoservo::core::monotonicUtime() - open_start) / 1e3;
  ASSERT_EQ(run->frameCount(), static_cast<int>(seq.frame_files.size()));
  EXPECT_NEAR(run->info().pixel_spacing_mm, kPatientSpacingMm, 1e-12);

  const int64_t frames_start = endoservo::core::monotonicUtime();
  for (int i = 0; i < run->frameCount(); ++i) (void)run->frame(i);
  const double frame_ms = static_cast<double>(endoservo::core::monotonicUtime() - frames_start) / 1e3 /
                          run->frameCount();

  ev::ImageFilesSource from_folder(seq.frame_files);
  ev::DicomFileSource from_dicom(run);
  std::vector<endoservo::tracking::Box> folder_boxes, dicom_boxes;
  const ev::Summary a = track(from_folder, seq, kPatientSpacingMm, folder_boxes);
  const ev::Summary b = track(from_dicom, seq, run->info().pixel_spacing_mm, dicom_boxes);
  std::printf("%s folder: %s\n%s dicom:  %s (file opened in %.1f ms, %.3f ms per frame to grey)\n",
              GetParam(), ev::formatSummaryLine(a).c_str(), GetParam(), ev::formatSummaryLine(b).c_str(),
              open_ms, frame_ms);
  ASSERT_EQ(folder_boxes.size(), dicom_boxes.size());
  for (size_t i = 0; i < folder_boxes.size(); ++i) {
    EXPECT_EQ(folder_boxes[i].cx, dicom_boxes[i].cx) << "frame " << i;
    EXPECT_EQ(folder_boxes[i].cy, dicom_boxes[i].cy) << "frame " << i;
    EXPECT_EQ(folder_boxes[i].width, dicom_boxes[i].width) << "frame " << i;
  }
  EXPECT_EQ(a.precision_at_5, b.precision_at_5);
  EXPECT_EQ(a.precision_at_1_mm, b.precision_at_1_mm);
  EXPECT_EQ(a.success_at_0_5, b.success_at_0_5);
  EXPECT_EQ(a.auc, b.auc);
}

INSTANTIATE_TEST_SUITE_P(ValSequences, DicomTracking,
                         ::testing::Values("val_fluoro", "val_phantom", "val_clutter", "val_crossings"));
