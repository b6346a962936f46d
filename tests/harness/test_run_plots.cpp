// The main job's plots: samples.csv and marks.csv beside plots.png, every stop, bifurcation
// and the arrival marked, gnuplot's picture written.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include "endoservo/evaluation/gnuplot.hpp"
#include "endoservo/harness/error.hpp"
#include "endoservo/harness/run_plots.hpp"

namespace fs = std::filesystem;
namespace harness = endoservo::harness;
namespace supervisor = endoservo::supervisor;
namespace control = endoservo::control;

namespace {

constexpr int64_t kStartUtime = 5'000'000;

std::vector<std::string> lines(const fs::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}

control::Event event(double t_s, supervisor::State from, supervisor::State to, supervisor::Reason why,
                     const std::string& text) {
  control::Event e;
  e.utime = kStartUtime + static_cast<int64_t>(t_s * 1e6);
  e.transition.from = from;
  e.transition.to = to;
  e.transition.reason = why;
  e.transition.text = text;
  return e;
}

struct Folder {
  Folder() : path(fs::temp_directory_path() / ("run_plots_" + std::to_string(::getpid()))) { fs::remove_all(path); }
  ~Folder() { fs::remove_all(path); }
  fs::path path;
};

}  // namespace

TEST(RunPlots, StopsAndArrivalBecomeMarksWithTheirReason) {
  using S = supervisor::State;
  using R = supervisor::Reason;
  const std::vector<control::Event> events = {
      event(1.0, S::kArmed, S::kAuto, R::kAutoRequested, "auto requested"),
      event(2.5, S::kAuto, S::kHold, R::kDeadManReleased, "dead-man released"),
      event(3.0, S::kHold, S::kAuto, R::kAutoRequested, ""),
      event(4.0, S::kAuto, S::kFault, R::kForceHardLimit, "force 1.6 N over the hard limit"),
      event(9.0, S::kAuto, S::kHold, R::kArrived, "arrived")};
  const auto marks = harness::stopMarks(events, kStartUtime);
  ASSERT_EQ(marks.size(), 3u);
  EXPECT_EQ(marks[0].kind, harness::MarkKind::kHold);
  EXPECT_DOUBLE_EQ(marks[0].t_s, 2.5);
  EXPECT_EQ(marks[0].label, std::string("hold: ") + supervisor::toString(R::kDeadManReleased));
  EXPECT_EQ(marks[0].detail, "dead-man released");
  EXPECT_EQ(marks[1].kind, harness::MarkKind::kFault);
  EXPECT_EQ(marks[1].label, std::string("fault: ") + supervisor::toString(R::kForceHardLimit));
  EXPECT_EQ(marks[1].detail, "force 1.6 N over the hard limit");
  EXPECT_EQ(marks[2].kind, harness::MarkKind::kArrival);
  EXPECT_DOUBLE_EQ(marks[2].t_s, 9.0);
}

TEST(RunPlots, SegmentWatchMarksEachChangeOfBranch) {
  harness::SegmentWatch watch;
  watch.observe(0.0, "trunk");
  watch.observe(1.0, "trunk");
  watch.observe(2.0, "upper");
  watch.observe(3.0, "trunk");
  ASSERT_EQ(watch.passages().size(), 2u);
  EXPECT_EQ(watch.passages()[0].label, "trunk -> upper");
  EXPECT_DOUBLE_EQ(watch.passages()[0].t_s, 2.0);
  EXPECT_EQ(watch.passages()[1].label, "upper -> trunk");
}

TEST(RunPlots, WritesCsvBesideThePicture) {
  Folder folder;
  std::vector<control::Sample> samples;
  for (int i = 0; i < 2000; ++i) {
    control::Sample s;
    s.utime = kStartUtime + i * 5000;  // 5 ms periods: 10 s
    s.state = i < 200 ? supervisor::State::kArmed : supervisor::State::kAuto;
    s.target_error_px = i < 100 ? -1.0 : 300.0 - i * 0.15;
    s.force_n = 0.2 + 0.0002 * i;
    s.push_mm_s = i < 200 ? 0.0 : 6.0;
    s.rotation_deg_s = (i % 400) < 50 ? 90.0 : 0.0;
    samples.push_back(s);
  }
  supervisor::Limits limits{};
  limits.force_warning_n = 1.0;
  limits.force_hard_limit_n = 1.5;
  const std::vector<harness::PlotMark> marks = {
      {4.2, harness::MarkKind::kBifurcation, "trunk -> upper", "the true tip went from trunk -> upper"},
      {6.0, harness::MarkKind::kHold, "hold: track lost", "tracker lost, similarity 0.21"},
      {9.5, harness::MarkKind::kArrival, "arrived", "arrived"}};
  harness::writeRunPlots(folder.path, samples, marks, limits, kStartUtime);

  const auto csv = lines(folder.path / "samples.csv");
  ASSERT_EQ(csv.size(), 2001u);
  EXPECT_EQ(csv[0], "t_s,state,target_error_px,force_n,push_mm_s,rotation_deg_s,push_position_mm,rotation_position_deg");
  EXPECT_EQ(csv[1].substr(0, 20), "0.0000,armed,nan,0.2");
  const auto marks_csv = lines(folder.path / "marks.csv");
  ASSERT_EQ(marks_csv.size(), 4u);
  EXPECT_EQ(marks_csv[0], "t_s,kind,label,detail");
  EXPECT_EQ(marks_csv[2], "6,hold,hold: track lost,\"tracker lost, similarity 0.21\"");
  const auto script = lines(folder.path / "plots.gp");
  int arrows = 0;
  for (const auto& l : script) arrows += l.rfind("set arrow from", 0) == 0;
  EXPECT_EQ(arrows, 3);
  const cv::Mat png = cv::imread((folder.path / "plots.png").string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.size(), cv::Size(1400, 1200));
}

TEST(RunPlots, NoSamplesIsAnError) {
  Folder folder;
  EXPECT_THROW(harness::writeRunPlots(folder.path, {}, {}, supervisor::Limits{}, 0), harness::HarnessError);
}
