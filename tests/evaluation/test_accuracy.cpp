// Accuracy floors on the public sequences in ENDOSERVO_DATA_DIR (../shared/data), grey and
// colour, with the default tracker config: what the tracker really reaches there, measured
// and then set a little below (see the table in the README). A floor that fails means the
// tracker got worse on real video.
#include <gtest/gtest.h>

#include <filesystem>
#include <ostream>

#include "endoservo/core/config.hpp"
#include "endoservo/evaluation/metrics.hpp"
#include "endoservo/evaluation/run.hpp"
#include "endoservo/evaluation/sequence.hpp"
#include "endoservo/tracking/asms_tracker.hpp"

namespace ev = endoservo::evaluation;
namespace fs = std::filesystem;

namespace {

struct Floor {
  const char* sequence;
  bool grey;
  double precision_at_5;
  double precision_at_20;
  double success_at_0_5;
  double auc;
};

// Measured on 2026-12-15 with the tracker of issue 8 (marker centring, wire-tip search,
// background share 0.7 in grey and 1 in colour) and the default config/tracker.yaml:
//   sequence       mode    p@5    p@20   s@0.5  auc
//   otb_crossing   grey    0.767  1.000  1.000  0.678
//   otb_crossing   colour  0.758  1.000  0.967  0.683
//   vot2014_car    grey    0.234  0.663  0.520  0.447
//   vot2014_car    colour  0.560  0.754  0.671  0.547
//   vot2015_ball1  grey    0.067  0.295  0.190  0.196
//   vot2015_ball1  colour  0.724  1.000  1.000  0.668
// Each floor is about 0.03 below its measured value (a frame or two of slack on these
// 105-252 frame sequences), so a real regression fails and a rounding difference does not.
const Floor kFloors[] = {
    // sequence        grey   p@5   p@20  s@0.5  auc
    {"otb_crossing",  true,  0.73, 0.97, 0.97, 0.64},
    {"otb_crossing",  false, 0.72, 0.97, 0.93, 0.65},
    {"vot2014_car",   true,  0.20, 0.63, 0.49, 0.41},
    {"vot2014_car",   false, 0.53, 0.72, 0.64, 0.51},
    {"vot2015_ball1", true,  0.04, 0.26, 0.16, 0.16},
    {"vot2015_ball1", false, 0.69, 0.97, 0.97, 0.63},
};

// So that a failing case is named by its sequence and mode, not by the bytes of the struct.
void PrintTo(const Floor& f, std::ostream* os) {
  *os << f.sequence << (f.grey ? " grey" : " colour");
}

class Accuracy : public ::testing::TestWithParam<Floor> {};

std::string caseName(const ::testing::TestParamInfo<Floor>& info) {
  return std::string(info.param.sequence) + (info.param.grey ? "_grey" : "_colour");
}

}  // namespace

TEST_P(Accuracy, ReachesItsFloor) {
  const Floor& floor = GetParam();
  const fs::path data_dir = ENDOSERVO_DATA_DIR;
  ASSERT_TRUE(fs::is_directory(data_dir))
      << "ENDOSERVO_DATA_DIR=" << data_dir
      << " does not exist: these tests need the public tracking sequences (shared/data beside "
         "the source tree); configure with -DENDOSERVO_DATA_DIR=/path/to/shared/data";
  const auto sequence = ev::openSequenceFolder(data_dir / floor.sequence, ev::BoxOrigin::kOneBased);

  const auto doc = endoservo::core::ConfigDocument::load(endoservo::core::defaultConfigPath("tracker.yaml"));
  auto params = endoservo::tracking::TrackerParams::fromConfig(doc.section("tracker"));
  params.force_grey = floor.grey;

  ev::ImageFilesSource frames(sequence.frame_files);
  const ev::TrackedRun run = ev::trackFrames(frames, sequence.ground_truth.front(),
                                             {sequence.ground_truth_file.string(), 1}, params);
  ASSERT_EQ(run.results.size(), sequence.ground_truth.size());
  const ev::Summary s = ev::summarise(ev::scoreFrames(run.boxes(), sequence.ground_truth), run.update_ms);
  RecordProperty("summary", ev::formatSummaryLine(s));
  std::printf("%s %s: %s\n", floor.sequence, floor.grey ? "grey" : "colour",
              ev::formatSummaryLine(s).c_str());
  EXPECT_GE(s.precision_at_5, floor.precision_at_5);
  EXPECT_GE(s.precision_at_20, floor.precision_at_20);
  EXPECT_GE(s.success_at_0_5, floor.success_at_0_5);
  EXPECT_GE(s.auc, floor.auc);
}

INSTANTIATE_TEST_SUITE_P(PublicSequences, Accuracy, ::testing::ValuesIn(kFloors), caseName);
