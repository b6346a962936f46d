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

// Provisional floors, about 0.1 below what the tracker reached on 2026-12-13 at 12:10; to be
// re-measured with the tracker's final code.
const Floor kFloors[] = {
    // sequence        grey   p@5   p@20  s@0.5  auc
    {"otb_crossing",  true,  0.60, 0.90, 0.90, 0.60},
    {"otb_crossing",  false, 0.65, 0.90, 0.85, 0.60},
    {"vot2014_car",   true,  0.05, 0.55, 0.35, 0.30},
    {"vot2014_car",   false, 0.45, 0.60, 0.55, 0.45},
    {"vot2015_ball1", true,  0.00, 0.10, 0.05, 0.05},
    {"vot2015_ball1", false, 0.60, 0.90, 0.90, 0.55},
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
