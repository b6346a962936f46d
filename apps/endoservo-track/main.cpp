// endoservo-track: runs the ASMS tip tracker offline and scores it with the OTB metrics.
//
//   endoservo-track SEQUENCE_FOLDER [--out boxes.txt] [--plots DIR] [--grey] [--display]
//   endoservo-track FOLDER_OF_SEQUENCES            (a table, one row per sequence + mean)
//   endoservo-track VIDEO --init x,y,w,h [--groundtruth FILE]
//   endoservo-track RUN.dcm --groundtruth FILE     (a DICOM cine run; or --init x,y,w,h)
//   endoservo-track --synthetic [--synthetic-size 640x480] [--synthetic-colour]
//
// Boxes in files and on the command line are x,y,w,h of the top-left corner, 1-based as in OTB
// (--zero-based for 0-based files). With ground truth, one line is printed per sequence:
//   precision@5=... precision@20=... success@0.5=... auc=... ms_per_frame=...
// where ms_per_frame is the median duration of the tracker's update() alone. When the pixel
// spacing is known (a DICOM run's tags, or --pixel-spacing-mm), precision@1mm=... follows
// precision@5. A DICOM run's frame time and spacing, with the tags they came from, go to stderr.
// Exit status: 0 done, 1 bad input or a run that failed (the message names file and line),
// CLI11's own codes (>= 100) for a bad command line.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "endoservo/core/clock.hpp"
#include "endoservo/core/config.hpp"
#include "endoservo/core/log.hpp"
#include "endoservo/dicom/error.hpp"
#include "endoservo/evaluation/box_io.hpp"
#include "endoservo/evaluation/dicom_source.hpp"
#include "endoservo/evaluation/errors.hpp"
#include "endoservo/evaluation/metrics.hpp"
#include "endoservo/evaluation/plots.hpp"
#include "endoservo/evaluation/run.hpp"
#include "endoservo/evaluation/sequence.hpp"
#include "endoservo/evaluation/synthetic.hpp"
#include "endoservo/tracking/asms_tracker.hpp"
#include "frame_display.hpp"

namespace ev = endoservo::evaluation;
namespace fs = std::filesystem;
using endoservo::tracking::Box;

namespace {

constexpr const char* kApp = "endoservo-track";
constexpr int kExitBadInput = 1;
// Width of the progress bar in characters (fits an 80-column terminal with its counters).
constexpr int kProgressBarChars = 40;

struct Options {
  std::string input;
  bool synthetic = false;
  std::string synthetic_size = "640x480";
  std::string synthetic_target = "40x40";
  int synthetic_frames = 200;
  bool synthetic_colour = false;
  unsigned synthetic_seed = 1;
  std::string init;
  std::string groundtruth;
  bool zero_based = false;
  std::string config;
  std::vector<std::string> overrides;
  bool grey = false;
  std::string out;
  std::string plots;
  bool display = false;
  double display_fps = 25.0;
  double pixel_spacing_mm = 0.0;  ///< 0: the input's own (a DICOM run's), else unknown
  std::string log_level = "warn";
};

/// One thing to track: where its frames come from, its initial box, its ground truth.
struct Job {
  std::string name;
  std::function<std::unique_ptr<ev::FrameSource>()> open_frames;
  Box initial_box;
  ev::BoxSource initial_box_source;
  std::vector<Box> truth;  ///< empty: no metrics
  std::string truth_file;  ///< for messages
  int frame_count = -1;    ///< -1 unknown (video)
  bool check_truth_on_first_frame = false;
  double pixel_spacing_mm = 0.0;  ///< mm per px of the frames; 0 unknown (no precision@1mm)
};

struct JobResult {
  std::string name;
  ev::TrackedRun run;
  std::optional<ev::Summary> summary;
  ev::FrameScores scores;
};

// Progress over all jobs, drawn on stdout only when it is a terminal.
class Progress {
 public:
  Progress(int total_frames, bool enabled) : total_(total_frames), enabled_(enabled && total_frames > 0) {}
  void frameDone(const std::string& name) {
    ++done_;
    if (!enabled_) return;
    const int filled = static_cast<int>(static_cast<long>(kProgressBarChars) * done_ / total_);
    std::printf("\r[%s%s] %d/%d %s\033[K", std::string(filled, '#').c_str(),
                std::string(kProgressBarChars - filled, '.').c_str(), done_, total_, name.c_str());
    std::fflush(stdout);
  }
  void clear() {
    if (!enabled_) return;
    std::printf("\r\033[K");
    std::fflush(stdout);
  }

 private:
  int total_;
  bool enabled_;
  int done_ = 0;
};

ev::BoxOrigin origin(const Options& o) {
  return o.zero_based ? ev::BoxOrigin::kZeroBased : ev::BoxOrigin::kOneBased;
}

endoservo::tracking::TrackerParams trackerParams(const Options& o) {
  const std::string path = o.config.empty() ? endoservo::core::defaultConfigPath("tracker.yaml") : o.config;
  auto doc = endoservo::core::ConfigDocument::load(path);
  std::vector<std::string> assignments;
  for (std::string assignment : o.overrides) {
    // "epsilon=0.2" is short for "tracker.epsilon=0.2".
    const auto eq = assignment.find('=');
    if (eq != std::string::npos && assignment.substr(0, eq).find('.') == std::string::npos) {
      assignment = "tracker." + assignment;
    }
    assignments.push_back(assignment);
  }
  endoservo::core::applyOverrides({&doc}, assignments);
  auto params = endoservo::tracking::TrackerParams::fromConfig(doc.section("tracker"));
  if (o.grey) params.force_grey = true;
  params.validate();
  return params;
}

std::pair<int, int> parseSize(const std::string& text, const char* option) {
  int w = 0, h = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &w, &x, &h, &extra) != 3 || (x != 'x' && x != 'X') ||
      w <= 0 || h <= 0) {
    throw ev::MalformedBox(option, 0, "expected WIDTHxHEIGHT such as 640x480, got '" + text + "'");
  }
  return {w, h};
}

std::vector<Job> syntheticJobs(const Options& o, std::shared_ptr<ev::SyntheticSequence>& keep) {
  ev::SyntheticParams p;
  std::tie(p.width_px, p.height_px) = parseSize(o.synthetic_size, "--synthetic-size");
  const auto [target_w, target_h] = parseSize(o.synthetic_target, "--synthetic-target");
  p.target_width_px = target_w;
  p.target_height_px = target_h;
  p.frame_count = o.synthetic_frames;
  p.period_frames = std::max(1, o.synthetic_frames);
  p.colour = o.synthetic_colour;
  p.seed = o.synthetic_seed;
  try {
    keep = std::make_shared<ev::SyntheticSequence>(p);
  } catch (const std::invalid_argument& e) {
    throw ev::InvalidBox("--synthetic-target", 0, e.what());
  }
  Job job;
  job.name = std::string("synthetic_") + (p.colour ? "colour_" : "grey_") + o.synthetic_size;
  auto seq = keep;
  job.open_frames = [seq] { return std::make_unique<ev::SyntheticFrames>(*seq); };
  job.initial_box = seq->truthAt(0);
  job.initial_box_source = {"synthetic sequence", 0};
  for (int i = 0; i < seq->frameCount(); ++i) job.truth.push_back(seq->truthAt(i));
  job.truth_file = "synthetic sequence";
  job.frame_count = seq->frameCount();
  return {job};
}

Box initBox(const Options& o) {
  return ev::parseBoxLine(o.init, origin(o), "--init", 0);
}

std::vector<Job> folderJobs(const Options& o) {
  std::vector<Job> jobs;
  const auto folders = ev::findSequenceFolders(o.input);
  if (folders.size() > 1 && !o.groundtruth.empty()) {
    throw ev::MissingInput(o.groundtruth, 0, "--groundtruth applies to one sequence or video, not to a folder of sequences");
  }
  for (const auto& folder : folders) {
    const bool need_truth = o.init.empty() && o.groundtruth.empty();
    ev::SequenceFolder seq = ev::openSequenceFolder(
        folder, origin(o), need_truth ? ev::GroundTruth::kRequired : ev::GroundTruth::kOptional);
    if (!o.groundtruth.empty()) {
      seq.ground_truth_file = o.groundtruth;
      seq.ground_truth = ev::readBoxFile(o.groundtruth, origin(o));
      if (seq.ground_truth.size() != seq.frame_files.size()) {
        throw ev::MalformedBox(o.groundtruth, 0,
                               std::to_string(seq.ground_truth.size()) + " boxes for " +
                                   std::to_string(seq.frame_files.size()) + " frames");
      }
    }
    // Boxes that cannot fit the frames are an input error, found before tracking starts.
    if (!seq.ground_truth.empty()) {
      ev::checkGroundTruthFits(seq.ground_truth, seq.ground_truth_file.string(),
                               ev::readFrame(seq.frame_files[0]).size());
    }
    Job job;
    job.name = seq.name;
    const auto files = seq.frame_files;
    job.open_frames = [files] { return std::make_unique<ev::ImageFilesSource>(files); };
    if (!o.init.empty()) {
      job.initial_box = initBox(o);
      job.initial_box_source = {"--init", 0};
    } else {
      job.initial_box = seq.ground_truth.front();
      job.initial_box_source = {seq.ground_truth_file.string(), 1};
    }
    job.truth = seq.ground_truth;
    job.truth_file = seq.ground_truth_file.string();
    job.frame_count = static_cast<int>(seq.frame_files.size());
    job.pixel_spacing_mm = o.pixel_spacing_mm;
    jobs.push_back(std::move(job));
  }
  return jobs;
}

std::vector<Job> videoJobs(const Options& o) {
  if (o.init.empty()) {
    throw ev::MissingInput(o.input, 0, "a video file needs the initial box: --init x,y,w,h");
  }
  Job job;
  job.name = fs::path(o.input).stem().string();
  const std::string file = o.input;
  {
    ev::VideoFileSource probe(file);  // fails early on a missing or unreadable video
    job.frame_count = probe.frameCount();
  }
  job.open_frames = [file] { return std::make_unique<ev::VideoFileSource>(file); };
  job.initial_box = initBox(o);
  job.initial_box_source = {"--init", 0};
  if (!o.groundtruth.empty()) {
    job.truth = ev::readBoxFile(o.groundtruth, origin(o));
    job.truth_file = o.groundtruth;
    job.check_truth_on_first_frame = true;
  }
  job.pixel_spacing_mm = o.pixel_spacing_mm;
  return {job};
}

// A DICOM cine run: its first box from --init or the ground truth's first line, as a folder's.
std::vector<Job> dicomJobs(const Options& o) {
  if (o.init.empty() && o.groundtruth.empty()) {
    throw ev::MissingInput(o.input, 0, "a DICOM run needs --groundtruth FILE or the initial box --init x,y,w,h");
  }
  auto run = std::make_shared<const endoservo::dicom::CineReader>(o.input);
  const auto& info = run->info();
  const std::string timing = info.frame_time_ms > 0
                                 ? std::to_string(info.frame_time_ms) + " ms from " + info.frame_time_source
                                 : std::string("unknown");
  const std::string spacing = info.pixel_spacing_mm > 0
                                  ? std::to_string(info.pixel_spacing_mm) + " mm from " + info.spacing_text
                                  : "unknown (" + info.spacing_text + ")";
  std::fprintf(stderr, "%s: %s: %s, %d frames of %dx%d, frame time %s, pixel spacing %s; grey: %s\n", kApp,
               o.input.c_str(), info.modality.c_str(), info.frame_count, info.columns, info.rows,
               timing.c_str(), spacing.c_str(), info.grey_mapping.c_str());
  if (o.pixel_spacing_mm > 0) {
    std::fprintf(stderr, "%s: --pixel-spacing-mm %g used instead of the file's\n", kApp, o.pixel_spacing_mm);
  }
  Job job;
  job.name = fs::path(o.input).stem().string();
  job.frame_count = run->frameCount();
  job.open_frames = [run] { return std::make_unique<ev::DicomFileSource>(run); };
  if (!o.groundtruth.empty()) {
    job.truth = ev::readBoxFile(o.groundtruth, origin(o));
    job.truth_file = o.groundtruth;
    ev::checkGroundTruthFits(job.truth, job.truth_file, {info.columns, info.rows});
  }
  if (!o.init.empty()) {
    job.initial_box = initBox(o);
    job.initial_box_source = {"--init", 0};
  } else {
    job.initial_box = job.truth.front();
    job.initial_box_source = {o.groundtruth, 1};
  }
  job.pixel_spacing_mm = o.pixel_spacing_mm > 0 ? o.pixel_spacing_mm : info.pixel_spacing_mm;
  return {job};
}

JobResult runJob(const Job& job, const endoservo::tracking::TrackerParams& params,
                 endoservo::track_app::FrameDisplay* display, double display_fps,
                 Progress& progress) {
  auto frames = job.open_frames();
  const int64_t display_period_us = display_fps > 0.0 ? static_cast<int64_t>(1e6 / display_fps) : 0;
  int64_t next_show_utime = endoservo::core::monotonicUtime();
  ev::FrameObserver observer = [&](int index, const cv::Mat& frame,
                                   const endoservo::tracking::TrackResult& result) {
    // A video's ground truth meets its frame size only now (folders are checked up front).
    if (index == 0 && job.check_truth_on_first_frame) {
      ev::checkGroundTruthFits(job.truth, job.truth_file, frame.size());
    }
    progress.frameDone(job.name);
    if (display) {
      std::optional<Box> truth;
      if (index < static_cast<int>(job.truth.size())) truth = job.truth[static_cast<size_t>(index)];
      display->show(frame, result, truth, index);
      // Offline tracking runs far faster than a person can watch: pace the shown frames.
      if (display_period_us > 0) {
        next_show_utime = std::max(next_show_utime + display_period_us, endoservo::core::monotonicUtime());
        endoservo::core::sleepUntilMonotonic(next_show_utime);
      }
    }
  };
  JobResult out;
  out.name = job.name;
  out.run = ev::trackFrames(*frames, job.initial_box, job.initial_box_source, params, observer);
  if (!job.truth.empty()) {
    if (job.truth.size() != out.run.results.size()) {
      throw ev::MalformedBox(job.truth_file, 0,
                             "ground truth has " + std::to_string(job.truth.size()) +
                                 " boxes, the video " + std::to_string(out.run.results.size()) +
                                 " frames");
    }
    out.scores = ev::scoreFrames(out.run.boxes(), job.truth);
    out.summary = ev::summarise(out.scores, out.run.update_ms, job.pixel_spacing_mm);
  }
  return out;
}

void printTable(const std::vector<JobResult>& results) {
  size_t name_width = 8;
  bool in_mm = !results.empty();  // a precision@1mm column when every sequence has a spacing
  for (const auto& r : results) {
    name_width = std::max(name_width, r.name.size());
    in_mm = in_mm && r.summary && r.summary->precision_at_1_mm;
  }
  const int w = static_cast<int>(name_width);
  std::printf("%-*s %7s %12s%s %13s %12s %6s %13s\n", w, "sequence", "frames", "precision@5",
              in_mm ? " precision@1mm" : "", "precision@20", "success@0.5", "auc", "ms_per_frame");
  auto row = [&](const std::string& name, const ev::Summary& s) {
    char mm[32] = "";
    if (in_mm) std::snprintf(mm, sizeof mm, " %13.3f", s.precision_at_1_mm.value_or(0.0));
    std::printf("%-*s %7zu %12.3f%s %13.3f %12.3f %6.3f %13.4f\n", w, name.c_str(), s.frames,
                s.precision_at_5, mm, s.precision_at_20, s.success_at_0_5, s.auc, s.ms_per_frame);
  };
  std::vector<ev::Summary> scored;
  for (const auto& r : results) {
    if (r.summary) {
      row(r.name, *r.summary);
      scored.push_back(*r.summary);
    } else {
      std::printf("%-*s %7zu %12s %13s %12s %6s %13.4f\n", w, r.name.c_str(), r.run.results.size(),
                  "-", "-", "-", "-", ev::median(r.run.update_ms));
    }
  }
  if (!scored.empty()) row("mean", ev::meanSummary(scored));
}

void writeOutputs(const Options& o, const std::vector<JobResult>& results) {
  if (!o.out.empty()) {
    if (results.size() == 1) {
      const fs::path parent = fs::path(o.out).parent_path();
      std::error_code ec;
      if (!parent.empty()) fs::create_directories(parent, ec);
      ev::writeBoxFile(o.out, results[0].run.boxes(), origin(o));
    } else {
      // Several sequences: --out is a folder with one <sequence>.txt per sequence.
      std::error_code ec;
      fs::create_directories(o.out, ec);
      if (ec) throw ev::WriteError(o.out, 0, "cannot create folder: " + ec.message());
      for (const auto& r : results) {
        ev::writeBoxFile((fs::path(o.out) / (r.name + ".txt")).string(), r.run.boxes(), origin(o));
      }
    }
  }
  if (!o.plots.empty()) {
    std::vector<ev::ScoredRun> runs;
    for (const auto& r : results) {
      if (r.summary) runs.push_back({r.name, r.scores});
    }
    if (runs.empty()) {
      spdlog::warn("--plots: no ground truth, so no precision or success plot");
      return;
    }
    for (const auto& file : ev::writeOtbPlots(o.plots, runs)) spdlog::info("wrote {}", file.string());
  }
}

int run(const Options& o) {
  const auto params = trackerParams(o);
  std::shared_ptr<ev::SyntheticSequence> synthetic;
  std::vector<Job> jobs;
  if (o.synthetic) {
    jobs = syntheticJobs(o, synthetic);
  } else if (o.input.empty()) {
    throw ev::MissingInput("INPUT", 0, "give a sequence folder, a folder of sequences, a video file, or --synthetic");
  } else if (fs::is_directory(o.input)) {
    jobs = folderJobs(o);
  } else if (fs::exists(o.input)) {
    jobs = ev::isDicomFile(o.input) ? dicomJobs(o) : videoJobs(o);
  } else {
    throw ev::MissingInput(o.input, 0, "no such file or folder");
  }

  std::unique_ptr<endoservo::track_app::FrameDisplay> display;
  if (o.display) display = std::make_unique<endoservo::track_app::FrameDisplay>(kApp);

  int total_frames = 0;
  for (const auto& j : jobs) total_frames += std::max(0, j.frame_count);
  Progress progress(total_frames, jobs.size() > 1 && ::isatty(STDOUT_FILENO) == 1);

  std::vector<JobResult> results;
  for (const auto& job : jobs) {
    try {
      results.push_back(runJob(job, params, display.get(), o.display_fps, progress));
    } catch (...) {
      progress.clear();
      throw;
    }
  }
  progress.clear();

  if (results.size() == 1) {
    if (results[0].summary) {
      std::printf("%s\n", ev::formatSummaryLine(*results[0].summary).c_str());
    } else {
      std::fprintf(stderr, "%s: %zu frames tracked, no ground truth: no metrics (median update %.4f ms)\n",
                   kApp, results[0].run.results.size(), ev::median(results[0].run.update_ms));
    }
  } else {
    printTable(results);
  }
  writeOutputs(o, results);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  CLI::App app{"Runs the ASMS tip tracker on a sequence folder, a folder of sequences, a video or a "
               "generated sequence, and scores it with the OTB metrics (precision, success, AUC).",
               kApp};
  app.add_option("input", o.input,
                 "sequence folder (img/ + groundtruth.txt), folder of sequence folders, video file, or DICOM cine run (.dcm)");
  app.add_flag("--synthetic", o.synthetic, "track a generated sequence (textured target moving and scaling on noise)");
  app.add_option("--synthetic-size", o.synthetic_size, "generated frame size WIDTHxHEIGHT")->capture_default_str();
  app.add_option("--synthetic-target", o.synthetic_target, "generated target size WIDTHxHEIGHT at scale 1")
      ->capture_default_str();
  app.add_option("--synthetic-frames", o.synthetic_frames, "generated frame count")
      ->check(CLI::Range(2, 100000))->capture_default_str();
  app.add_flag("--synthetic-colour", o.synthetic_colour, "generate colour frames instead of grey");
  app.add_option("--synthetic-seed", o.synthetic_seed, "seed of the generated sequence")->capture_default_str();
  app.add_option("--init", o.init, "initial box x,y,w,h (needed for a video; overrides the ground truth's first box)");
  app.add_option("--groundtruth", o.groundtruth, "ground-truth file for a video (or instead of a folder's groundtruth.txt)");
  app.add_option("--pixel-spacing-mm", o.pixel_spacing_mm,
                 "mm per px of the frames, for precision@1mm (a DICOM run's own spacing is used when this is 0)")
      ->check(CLI::Range(0.0, 100.0));
  app.add_flag("--zero-based", o.zero_based, "box files and --init are 0-based (default: 1-based, as OTB)");
  app.add_option("--config", o.config, "tracker config file (default: config/tracker.yaml)");
  app.add_option("--set", o.overrides, "override a tracker parameter: tracker.KEY=VALUE (or KEY=VALUE); repeatable");
  app.add_flag("--grey", o.grey, "track colour frames on their luminance (TrackerParams::force_grey)");
  app.add_option("--out", o.out, "write the tracked boxes (x,y,w,h per frame); a folder for several sequences");
  app.add_option("--plots", o.plots, "write precision and success plots (PNG and CSV) into this folder");
  app.add_flag("--display", o.display, "show the frames with the boxes (ViSP X11 window)");
  app.add_option("--display-fps", o.display_fps, "with --display: frames shown per second (0 = as fast as tracked)")
      ->check(CLI::Range(0.0, 1000.0))->capture_default_str();
  app.add_option("--log-level", o.log_level, "trace, debug, info, warn, error, critical or off")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  try {
    // Logs go to stderr: stdout carries only the summary line or the table.
    spdlog::set_default_logger(spdlog::stderr_color_mt(kApp));
    endoservo::core::setupLogging(kApp, o.log_level);
    return run(o);
  } catch (const endoservo::evaluation::EvaluationError& e) {
    std::fprintf(stderr, "%s: error: %s\n", kApp, e.what());
  } catch (const endoservo::dicom::DicomError& e) {
    std::fprintf(stderr, "%s: error: %s\n", kApp, e.what());
  } catch (const endoservo::core::ConfigError& e) {
    std::fprintf(stderr, "%s: config error: %s\n", kApp, e.what());
  } catch (const endoservo::tracking::TrackingError& e) {
    std::fprintf(stderr, "%s: tracker error: %s\n", kApp, e.what());
  } catch (const endoservo::track_app::DisplayUnavailable& e) {
    std::fprintf(stderr, "%s: error: %s\n", kApp, e.what());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "%s: error: %s\n", kApp, e.what());
  }
  return kExitBadInput;
}
