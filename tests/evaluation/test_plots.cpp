// Precision and success plots: CSV holding the curves, PNG drawn from it by gnuplot.
#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <stdexcept>

#include <opencv2/imgcodecs.hpp>

#include "endoservo/evaluation/errors.hpp"
#include "endoservo/evaluation/gnuplot.hpp"
#include "endoservo/evaluation/plots.hpp"
#include "test_support.hpp"

namespace ev = endoservo::evaluation;

namespace {
ev::ScoredRun run(const std::string& label, std::vector<double> errors, std::vector<double> ious) {
  ev::ScoredRun r;
  r.label = label;
  r.scores.centre_error_px = std::move(errors);
  r.scores.iou = std::move(ious);
  return r;
}

std::vector<std::string> lines(const std::filesystem::path& file) {
  std::ifstream in(file);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}
}  // namespace

TEST(Plots, LegendLabelsCarryTheOtbFigures) {
  const auto runs = std::vector<ev::ScoredRun>{run("asms", {1, 30}, {0.9, 0.2})};
  const ev::Plot p = ev::precisionPlot(runs);
  ASSERT_EQ(p.curves.size(), 1u);
  EXPECT_EQ(p.curves[0].label, "[0.500] asms");  // precision at 20 px
  EXPECT_EQ(p.x.size(), 51u);
  const ev::Plot s = ev::successPlot(runs);
  // AUC: 0.9 beats 18 thresholds, 0.2 beats 4: 22 / 42.
  char expected[32];
  std::snprintf(expected, sizeof expected, "[%.3f] asms", 22.0 / 42.0);
  EXPECT_EQ(s.curves[0].label, expected);
}

TEST(Plots, WritesPngAndCsv) {
  ev::testing::TempFolder tmp;
  const auto runs = std::vector<ev::ScoredRun>{run("grey", {1, 2, 8, 40}, {0.9, 0.7, 0.4, 0.0}),
                                               run("colour", {1, 1, 1, 1}, {0.8, 0.8, 0.8, 0.8})};
  const auto files = ev::writeOtbPlots(tmp / "plots", runs, "crossing_");
  ASSERT_EQ(files.size(), 4u);
  for (const auto& f : files) EXPECT_TRUE(std::filesystem::exists(f)) << f;
  EXPECT_EQ(files[0].filename(), "crossing_precision.png");

  const cv::Mat png = cv::imread(files[0].string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.size(), cv::Size(800, 600));
  // Something was drawn in the curves' colours, not just axes (black/grey) on white.
  int coloured = 0;
  for (int y = 0; y < png.rows; ++y) {
    for (int x = 0; x < png.cols; ++x) {
      const cv::Vec3b v = png.at<cv::Vec3b>(y, x);
      if (std::max({v[0], v[1], v[2]}) - std::min({v[0], v[1], v[2]}) > 100) ++coloured;
    }
  }
  EXPECT_GT(coloured, 500);

  const auto csv = lines(files[1]);
  ASSERT_EQ(csv.size(), 52u);  // header + thresholds 0..50
  EXPECT_EQ(csv[0], "Location error threshold (px),[0.750] grey,[1.000] colour");
  EXPECT_EQ(csv[21], "20,0.750000,1.000000");
  const auto success = lines(files[3]);
  ASSERT_EQ(success.size(), 22u);  // header + 21 thresholds
  EXPECT_EQ(success[11], "0.5,0.500000,1.000000");
  // The script that drew each PNG stays beside it, naming its CSV.
  const auto script = lines(tmp / "plots" / "crossing_precision.gp");
  EXPECT_NE(std::find(script.begin(), script.end(), "set output 'crossing_precision.png'"), script.end());
}

TEST(Plots, GnuplotStringsKeepQuotes) {
  EXPECT_EQ(ev::gnuplotString("it's"), "'it''s'");
  EXPECT_EQ(ev::gnuplotString("[0.5] a,b"), "'[0.5] a,b'");
}

TEST(Plots, RejectsCurvesOfTheWrongLength) {
  ev::Plot p;
  p.x = {0, 1, 2};
  p.curves.push_back({"short", {0.5, 0.5}});
  EXPECT_THROW(ev::gnuplotScript(p, "p.csv", "p.png"), std::invalid_argument);
  p.x.clear();
  p.curves.clear();
  EXPECT_THROW(ev::gnuplotScript(p, "p.csv", "p.png"), std::invalid_argument);
}

TEST(Plots, UnwritableFolder) {
  ev::testing::TempFolder tmp;
  tmp.write("file", "x");
  EXPECT_THROW(ev::writeOtbPlots(tmp / "file/plots", {run("a", {1}, {1})}), ev::WriteError);
}
