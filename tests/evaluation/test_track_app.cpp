// endoservo-track end to end: the real executable on generated sequences, folders and a video,
// its summary line, table, plots and boxes, and every bad input via exit status and stderr.
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "dicom_test_files.hpp"
#include "endoservo/evaluation/box_io.hpp"
#include "endoservo/evaluation/sequence.hpp"
#include "endoservo/evaluation/synthetic.hpp"
#include "test_support.hpp"

namespace ev = endoservo::evaluation;
namespace fs = std::filesystem;
using ev::testing::TempFolder;

namespace {

struct Outcome {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string slurp(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Runs endoservo-track with `args`; `unset_display` removes DISPLAY from its environment.
Outcome runApp(const std::vector<std::string>& args, bool unset_display = false) {
  static int counter = 0;
  const fs::path out_file = fs::temp_directory_path() / ("endoservo-track-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter) + ".out");
  const fs::path err_file = fs::temp_directory_path() / ("endoservo-track-test-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + ".err");
  std::vector<std::string> argv_text = {ENDOSERVO_TRACK_APP};
  argv_text.insert(argv_text.end(), args.begin(), args.end());
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int out = ::open(out_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    const int err = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(out, STDOUT_FILENO);
    ::dup2(err, STDERR_FILENO);
    if (unset_display) ::unsetenv("DISPLAY");
    std::vector<char*> argv;
    for (auto& a : argv_text) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    ::_exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  Outcome o;
  o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  o.out = slurp(out_file);
  o.err = slurp(err_file);
  fs::remove(out_file);
  fs::remove(err_file);
  return o;
}

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// A small generated sequence written as a folder.
ev::SyntheticParams smallParams(bool colour = false) {
  ev::SyntheticParams p;
  p.width_px = 240;
  p.height_px = 180;
  p.frame_count = 30;
  p.period_frames = 30;
  p.colour = colour;
  return p;
}

fs::path writeSequence(const TempFolder& tmp, const std::string& name, bool colour = false) {
  const ev::SyntheticSequence seq(smallParams(colour));
  ev::writeSequenceFolder(seq, tmp / name);
  return tmp / name;
}

// Replaces line `line` (1-based) of the sequence's groundtruth.txt.
void replaceGroundTruthLine(const fs::path& folder, int line, const std::string& text) {
  std::ifstream in(folder / "groundtruth.txt");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  lines.at(static_cast<size_t>(line - 1)) = text;
  std::ofstream out(folder / "groundtruth.txt");
  for (const auto& l : lines) out << l << '\n';
}

const std::regex kSummaryLine(
    R"(precision@5=([0-9.]+) precision@20=([0-9.]+) success@0\.5=([0-9.]+) auc=([0-9.]+) ms_per_frame=([0-9.]+)\n)");

}  // namespace

TEST(TrackApp, SyntheticRunPrintsOneSummaryLineAndWritesPlots) {
  TempFolder tmp;
  const Outcome o = runApp({"--synthetic", "--synthetic-size", "320x240", "--synthetic-frames", "60",
                            "--plots", (tmp / "plots").string(), "--out", (tmp / "boxes.txt").string()});
  ASSERT_EQ(o.exit_code, 0) << o.err;
  std::smatch m;
  ASSERT_TRUE(std::regex_match(o.out, m, kSummaryLine)) << "stdout: '" << o.out << "'";
  for (int i = 1; i <= 4; ++i) {
    const double v = std::stod(m[i]);
    EXPECT_GE(v, 0.0);
    EXPECT_LE(v, 1.0);
  }
  EXPECT_GT(std::stod(m[5]), 0.0) << "update() takes some time";
  for (const char* f : {"precision.png", "precision.csv", "success.png", "success.csv"}) {
    EXPECT_TRUE(fs::exists(tmp / "plots" / f)) << f;
  }
  EXPECT_FALSE(cv::imread((tmp / "plots/success.png").string()).empty());
  const auto boxes = ev::readBoxFile((tmp / "boxes.txt").string(), ev::BoxOrigin::kOneBased);
  EXPECT_EQ(boxes.size(), 60u);
}

TEST(TrackApp, SequenceFolderGreyOnColourWithBoxesOut) {
  TempFolder tmp;
  const auto folder = writeSequence(tmp, "colour_seq", true);
  const Outcome o = runApp({folder.string(), "--grey", "--out", (tmp / "boxes.txt").string()});
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_TRUE(std::regex_match(o.out, kSummaryLine)) << o.out;
  std::ifstream boxes(tmp / "boxes.txt"), truth(folder / "groundtruth.txt");
  std::string first_box, first_truth;
  std::getline(boxes, first_box);
  std::getline(truth, first_truth);
  EXPECT_EQ(first_box, first_truth) << "frame 1's box is the initial box, in the same convention";
}

TEST(TrackApp, FolderOfSequencesGivesATable) {
  TempFolder tmp;
  writeSequence(tmp, "seq_a");
  writeSequence(tmp, "seq_b", true);
  const Outcome o = runApp({tmp.path().string(), "--out", (tmp / "boxes").string()});
  ASSERT_EQ(o.exit_code, 0) << o.err;
  std::istringstream lines(o.out);
  std::vector<std::string> rows;
  for (std::string l; std::getline(lines, l);) rows.push_back(l);
  ASSERT_EQ(rows.size(), 4u) << o.out;  // header, two sequences, mean
  EXPECT_TRUE(contains(rows[0], "precision@5") && contains(rows[0], "ms_per_frame")) << rows[0];
  EXPECT_EQ(rows[1].rfind("seq_a", 0), 0u) << rows[1];
  EXPECT_EQ(rows[2].rfind("seq_b", 0), 0u) << rows[2];
  EXPECT_EQ(rows[3].rfind("mean", 0), 0u) << rows[3];
  EXPECT_TRUE(fs::exists(tmp / "boxes/seq_a.txt"));
  EXPECT_TRUE(fs::exists(tmp / "boxes/seq_b.txt"));
}

TEST(TrackApp, VideoWithInitAndGroundTruth) {
  TempFolder tmp;
  const ev::SyntheticSequence seq(smallParams(true));
  const auto video = tmp / "clip.avi";
  {
    cv::VideoWriter writer(video.string(), cv::CAP_OPENCV_MJPEG,
                           cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), 25.0,
                           cv::Size(seq.params().width_px, seq.params().height_px));
    ASSERT_TRUE(writer.isOpened());
    cv::Mat frame;
    for (int i = 0; i < seq.frameCount(); ++i) {
      seq.render(i, frame);
      writer.write(frame);
    }
  }
  std::vector<endoservo::tracking::Box> truth;
  for (int i = 0; i < seq.frameCount(); ++i) truth.push_back(seq.truthAt(i));
  ev::writeBoxFile((tmp / "gt.txt").string(), truth, ev::BoxOrigin::kOneBased);
  const std::string init = ev::formatBoxLine(truth[0], ev::BoxOrigin::kOneBased);
  const Outcome o = runApp({video.string(), "--init", init, "--groundtruth", (tmp / "gt.txt").string()});
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_TRUE(std::regex_match(o.out, kSummaryLine)) << o.out;

  truth[4] = endoservo::tracking::Box::fromCorner(1000, 1000, 20, 20);
  ev::writeBoxFile((tmp / "bad_gt.txt").string(), truth, ev::BoxOrigin::kOneBased);
  const Outcome bad = runApp({video.string(), "--init", init, "--groundtruth", (tmp / "bad_gt.txt").string()});
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_TRUE(contains(bad.err, "bad_gt.txt:5:")) << bad.err;
  EXPECT_TRUE(bad.out.empty()) << bad.out;

  const Outcome no_init = runApp({video.string()});
  EXPECT_EQ(no_init.exit_code, 1);
  EXPECT_TRUE(contains(no_init.err, "--init")) << no_init.err;
}

TEST(TrackApp, MissingFolder) {
  TempFolder tmp;
  const Outcome o = runApp({(tmp / "nowhere").string()});
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_TRUE(contains(o.err, (tmp / "nowhere").string())) << o.err;
  EXPECT_TRUE(o.out.empty()) << o.out;

  fs::create_directories(tmp / "no_img");
  const Outcome no_img = runApp({(tmp / "no_img").string()});
  EXPECT_EQ(no_img.exit_code, 1);
  EXPECT_TRUE(contains(no_img.err, "img")) << no_img.err;
}

TEST(TrackApp, UnreadableFrame) {
  TempFolder tmp;
  const auto folder = writeSequence(tmp, "seq");
  tmp.write("seq/img/0005.png", "garbage, not a PNG");
  const Outcome o = runApp({folder.string()});
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_TRUE(contains(o.err, (folder / "img/0005.png").string())) << o.err;
}

TEST(TrackApp, MalformedGroundTruthLine) {
  TempFolder tmp;
  const auto folder = writeSequence(tmp, "seq");
  replaceGroundTruthLine(folder, 4, "12,13,fourteen,15");
  const Outcome o = runApp({folder.string()});
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_TRUE(contains(o.err, (folder / "groundtruth.txt").string() + ":4:")) << o.err;
}

TEST(TrackApp, InitialBoxOutsideTheImage) {
  TempFolder tmp;
  const auto folder = writeSequence(tmp, "seq");  // 240 x 180 frames
  replaceGroundTruthLine(folder, 1, "230,100,40,40");
  const Outcome o = runApp({folder.string()});
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_TRUE(contains(o.err, "groundtruth.txt:1:")) << o.err;
  EXPECT_TRUE(contains(o.err, "not inside the image")) << o.err;

  const auto good = writeSequence(tmp, "good");
  const Outcome init = runApp({good.string(), "--init", "-20,10,40,40"});
  EXPECT_EQ(init.exit_code, 1);
  EXPECT_TRUE(contains(init.err, "--init")) << init.err;
}

TEST(TrackApp, LaterGroundTruthBoxOutsideTheImage) {
  TempFolder tmp;
  const auto folder = writeSequence(tmp, "seq");
  replaceGroundTruthLine(folder, 9, "500,500,40,40");
  const Outcome o = runApp({folder.string()});
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_TRUE(contains(o.err, "groundtruth.txt:9:")) << o.err;
  EXPECT_TRUE(contains(o.err, "outside the image")) << o.err;
}

TEST(TrackApp, ZeroSizeBox) {
  TempFolder tmp;
  const auto folder = writeSequence(tmp, "seq");
  replaceGroundTruthLine(folder, 3, "50,50,0,20");
  const Outcome o = runApp({folder.string()});
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_TRUE(contains(o.err, "groundtruth.txt:3:")) << o.err;
  EXPECT_TRUE(contains(o.err, "zero or negative size")) << o.err;

  const auto good = writeSequence(tmp, "good");
  const Outcome init = runApp({good.string(), "--init", "50,50,20,0"});
  EXPECT_EQ(init.exit_code, 1);
  EXPECT_TRUE(contains(init.err, "--init")) << init.err;
}

TEST(TrackApp, ConfigOverrides) {
  // A valid override runs; a misspelt key is an error naming it.
  const Outcome ok = runApp({"--synthetic", "--synthetic-size", "160x120", "--synthetic-frames", "10",
                             "--set", "tracker.max_iter=5", "--set", "epsilon=0.2"});
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  const Outcome typo = runApp({"--synthetic", "--synthetic-frames", "10", "--set", "tracker.max_itre=5"});
  EXPECT_EQ(typo.exit_code, 1);
  EXPECT_TRUE(contains(typo.err, "max_itre")) << typo.err;
  const Outcome range = runApp({"--synthetic", "--synthetic-frames", "10", "--set", "tracker.max_iter=-3"});
  EXPECT_EQ(range.exit_code, 1);
  EXPECT_TRUE(contains(range.err, "max_iter")) << range.err;
}

TEST(TrackApp, DisplayWithoutAnXServerSaysSo) {
  const Outcome o = runApp({"--synthetic", "--synthetic-frames", "10", "--display"}, true);
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_TRUE(contains(o.err, "DISPLAY is not set")) << o.err;
}

TEST(TrackApp, BadCommandLine) {
  const Outcome o = runApp({"--no-such-option"});
  EXPECT_NE(o.exit_code, 0);
  EXPECT_TRUE(contains(o.err, "no-such-option")) << o.err;
  const Outcome size = runApp({"--synthetic", "--synthetic-size", "640by480"});
  EXPECT_EQ(size.exit_code, 1);
  EXPECT_TRUE(contains(size.err, "640by480")) << size.err;
}

namespace {

// The grey synthetic sequence's frames as a multi-frame XA run, with `tags` beside FrameTime.
fs::path writeDicomRun(const TempFolder& tmp, const fs::path& folder,
                       const std::vector<endoservo::dicom::testing::TextTag>& tags) {
  endoservo::dicom::testing::CineFile cine;
  const auto seq = ev::openSequenceFolder(folder, ev::BoxOrigin::kOneBased);
  for (const auto& f : seq.frame_files) cine.frames.push_back(ev::readFrame(f));
  cine.tags.insert(cine.tags.end(), tags.begin(), tags.end());
  const fs::path file = tmp / "run.dcm";
  endoservo::dicom::testing::writeCine(file, cine);
  return file;
}

// The figures of a summary line, ms_per_frame left out (it is a timing).
std::string figures(const std::string& line) {
  return line.substr(0, line.find(" ms_per_frame="));
}

}  // namespace

TEST(TrackApp, DicomRunScoresAsTheSameFramesInAFolder) {
  TempFolder tmp;
  const auto folder = writeSequence(tmp, "grey_seq");
  const fs::path run = writeDicomRun(tmp, folder, {{0x0018, 0x1164, "DS", "0.2\\0.2"}});
  const Outcome from_folder = runApp({folder.string(), "--pixel-spacing-mm", "0.2"});
  const Outcome from_dicom = runApp({run.string(), "--groundtruth", (folder / "groundtruth.txt").string()});
  ASSERT_EQ(from_folder.exit_code, 0) << from_folder.err;
  ASSERT_EQ(from_dicom.exit_code, 0) << from_dicom.err;
  EXPECT_TRUE(contains(from_dicom.out, "precision@1mm=")) << from_dicom.out;
  EXPECT_EQ(figures(from_dicom.out), figures(from_folder.out));
  EXPECT_TRUE(contains(from_dicom.err, "pixel spacing 0.2")) << from_dicom.err;
  EXPECT_TRUE(contains(from_dicom.err, "ImagerPixelSpacing (0018,1164)")) << from_dicom.err;
  EXPECT_TRUE(contains(from_dicom.err, "FrameTime (0018,1063)")) << from_dicom.err;
  // Without a spacing the line is the plain one.
  const Outcome plain = runApp({folder.string()});
  EXPECT_TRUE(std::regex_match(plain.out, kSummaryLine)) << plain.out;
}

TEST(TrackApp, BadDicomRunsAreNamed) {
  TempFolder tmp;
  const auto folder = writeSequence(tmp, "grey_seq");
  const fs::path run = writeDicomRun(tmp, folder, {{0x0008, 0x0060, "CS", "CT"}});
  const Outcome ct = runApp({run.string(), "--groundtruth", (folder / "groundtruth.txt").string()});
  EXPECT_EQ(ct.exit_code, 1);
  EXPECT_TRUE(contains(ct.err, run.string()) && contains(ct.err, "modality is CT")) << ct.err;
  const Outcome no_truth = runApp({run.string()});
  EXPECT_EQ(no_truth.exit_code, 1);
  EXPECT_TRUE(contains(no_truth.err, "--groundtruth")) << no_truth.err;
  const fs::path not_dicom = tmp.write("notes.dcm", "not a DICOM file\n");
  const Outcome text = runApp({not_dicom.string(), "--init", "1,1,5,5"});
  EXPECT_EQ(text.exit_code, 1);
  EXPECT_TRUE(contains(text.err, "dicom: " + not_dicom.string())) << text.err;
}
