// The tracker's ablation over every world at once: the default configuration, the
// paper's plain method, and each robustness addition switched off (and on, where it is off by
// default), on the shared sequences (public and the other renderer's, grey) and on the
// simulator's variations. Prints P@5 / S@0.5 per sequence and configuration as a Markdown
// table, the mean, the confidence figures (precision and recall of the low-confidence flag),
// the effect of a 1 px shift of the init box, and the median time per update.
//
//   bench_tracking_ablation [--data DIR] [--only NAME,...] [--config NAME] [--set k=v ...]
//                           [--try NAME:k=v,k=v ...]   (these configurations instead)
//                           [--dump DIR]   (each world as a sequence folder: img/ and groundtruth.txt)
//                           [--per-frame]  (each frame of the first configuration: centre
//                                           error, status and its text)
//
// Not a test: it asserts nothing. The world tests (tests/tracking/test_worlds.cpp) hold the
// floors.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "hard_worlds.hpp"
#include "world_sequences.hpp"

namespace w = endoservo::worlds;

namespace {

struct Config {
  std::string name;
  std::vector<std::string> overrides;
};

std::vector<Config> ablations() {
  return {
      {"default", {}},
      {"paper", {"background_weighting=false", "kernel_scale=1.0", "tip_search=false",
                 "marker_centring=false", "reacquire=false", "min_kernel_semi_axis_px=0.5",
                 "max_scale_step=2.0", "scale_update=paper"}},
      {"-background", {"background_weighting=false"}},
      {"grey share=1.0", {"background_share=1.0"}},
      {"-marker", {"marker_centring=false"}},
      {"-tip_search", {"tip_search=false"}},
      {"-reacquire", {"reacquire=false"}},
      {"kernel_scale=1.0", {"kernel_scale=1.0"}},
      {"+template", {"template_weight=0.3"}},
  };
}

std::string cell(double a, double b) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f / %.2f", a, b);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  std::string data_dir = ENDOSERVO_DATA_DIR;
  std::vector<std::string> only, extra;
  std::string only_config;
  std::string dump_dir;  // --dump DIR: each world as a sequence folder
  bool per_frame = false;
  std::vector<Config> tries;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--data" && i + 1 < argc) {
      data_dir = argv[++i];
    } else if (a == "--only" && i + 1 < argc) {
      std::string list = argv[++i];
      for (size_t p = 0; p != std::string::npos;) {
        const size_t q = list.find(',', p);
        only.push_back(list.substr(p, q == std::string::npos ? q : q - p));
        p = q == std::string::npos ? q : q + 1;
      }
    } else if (a == "--per-frame") {
      per_frame = true;
    } else if (a == "--dump" && i + 1 < argc) {
      dump_dir = argv[++i];
    } else if (a == "--config" && i + 1 < argc) {
      only_config = argv[++i];
    } else if (a == "--set" && i + 1 < argc) {
      extra.push_back(argv[++i]);
    } else if (a == "--try" && i + 1 < argc) {
      // NAME:key=value,key=value: one more configuration (replaces the standard ablations).
      const std::string t = argv[++i];
      const size_t colon = t.find(':');
      Config c{t.substr(0, colon), {}};
      if (colon != std::string::npos) {
        const std::string list = t.substr(colon + 1);
        for (size_t p = 0; p != std::string::npos;) {
          const size_t q = list.find(',', p);
          c.overrides.push_back(list.substr(p, q == std::string::npos ? q : q - p));
          p = q == std::string::npos ? q : q + 1;
        }
      }
      tries.push_back(c);
    } else {
      std::fprintf(stderr, "usage: %s [--data DIR] [--only NAME,...] [--config NAME] [--set k=v] [--try NAME:k=v,k=v] [--dump DIR] [--per-frame]\n",
                   argv[0]);
      return 2;
    }
  }
  auto wanted = [&](const std::string& n) {
    if (only.empty()) return true;
    for (const auto& o : only) if (o == n) return true;
    return false;
  };
  std::vector<w::Sequence> seqs;
  try {
    std::vector<std::string> shared;
    for (const char* n : {"val_fluoro", "val_phantom", "val_clutter", "otb_crossing",
                          "vot2014_car", "vot2015_ball1", "val_crossings"}) {
      if (wanted(n)) shared.push_back(n);
    }
    if (!shared.empty()) seqs = w::loadSharedSequences(data_dir, shared);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "bench_tracking_ablation: shared sequences unavailable (%s); "
                         "simulator variations only\n", e.what());
  }
  for (const auto& v : w::standardSimVariants()) {
    if (wanted(v.name)) seqs.push_back(w::renderSimVariant(v));
  }
  for (const auto& h : w::hardWorlds()) {
    if (wanted(h.name)) seqs.push_back(w::renderHardWorld(h));
  }

  if (!dump_dir.empty()) {
    // A sequence folder per world, as endoservo-track reads it (0-based boxes: --zero-based).
    for (const auto& s : seqs) {
      const std::filesystem::path folder = std::filesystem::path(dump_dir) / s.name;
      std::filesystem::create_directories(folder / "img");
      std::FILE* gt = std::fopen((folder / "groundtruth.txt").c_str(), "w");
      for (size_t k = 0; k < s.frames.size(); ++k) {
        char name[32];
        std::snprintf(name, sizeof name, "%05zu.png", k);
        cv::imwrite((folder / "img" / name).string(), s.frames[k]);
        const auto& b = s.truth[k];
        if (gt != nullptr) std::fprintf(gt, "%.2f,%.2f,%.2f,%.2f\n", b.left(), b.top(), b.width, b.height);
      }
      if (gt != nullptr) std::fclose(gt);
    }
  }
  std::vector<Config> configs = ablations();
  if (!tries.empty()) {
    configs = {Config{"default", {}}};
    configs.insert(configs.end(), tries.begin(), tries.end());
  }
  if (!extra.empty()) configs.insert(configs.begin() + 1, Config{"default+set", extra});
  if (!only_config.empty()) {
    std::vector<Config> keep;
    for (auto& c : configs) if (c.name == only_config || c.name == "default+set") keep.push_back(c);
    configs = keep;
  }

  // Header.
  std::printf("| sequence |");
  for (const auto& c : configs) std::printf(" %s |", c.name.c_str());
  std::printf("\n|---|");
  for (size_t i = 0; i < configs.size(); ++i) std::printf("---|");
  std::printf("\n");
  std::map<std::string, std::pair<double, double>> sums;
  std::vector<std::string> conf_rows, shift_rows, frame_rows;
  for (const auto& s : seqs) {
    std::printf("| %s |", s.name.c_str());
    for (const auto& c : configs) {
      const w::PassScores r = w::runPass(s, w::paramsWith(c.overrides));
      std::printf(" %s |", cell(r.precision_at_5, r.success_at_0_5).c_str());
      sums[c.name].first += r.precision_at_5;
      sums[c.name].second += r.success_at_0_5;
      if (&c == &configs.front()) {
        char buf[256];
        std::snprintf(buf, sizeof buf, "| %s | %d | %.2f | %d | %.2f | %d | %.3f |",
                      s.name.c_str(), r.flagged, r.flag_precision, r.wrong_10px, r.flag_recall,
                      r.hidden_not_lost, r.median_update_ms);
        conf_rows.push_back(buf);
        // A 1 px shift of the init box (as reading 0-based boxes as 1-based does).
        endoservo::tracking::Box shifted = s.truth[0];
        shifted.cx += 1.0;
        shifted.cy += 1.0;
        const w::PassScores sh = w::runPass(s, w::paramsWith(c.overrides), &shifted);
        std::snprintf(buf, sizeof buf, "| %s | %.2f | %.2f | %+.2f |", s.name.c_str(),
                      r.precision_at_5, sh.precision_at_5, sh.precision_at_5 - r.precision_at_5);
        shift_rows.push_back(buf);
        for (size_t k = 0; per_frame && k < r.results.size(); ++k) {
          const auto& t = r.results[k];
          std::snprintf(buf, sizeof buf, "| %s | %zu | %.2f | %.2f | %.2f | %s | %s |", s.name.c_str(),
                        k, k < r.centre_error_px.size() ? r.centre_error_px[k] : -1.0,
                        t.similarity, t.scale, endoservo::tracking::toString(t.status),
                        t.status_text);
          frame_rows.push_back(buf);
        }
      }
    }
    std::printf("\n");
    std::fflush(stdout);
  }
  std::printf("| **mean** |");
  for (const auto& c : configs) {
    std::printf(" **%s** |", cell(sums[c.name].first / seqs.size(), sums[c.name].second / seqs.size()).c_str());
  }
  std::printf("\n\nConfidence of `%s` (flagged = status not tracking; precision: flagged frames "
              "with error > 5 px; recall: frames with error > 10 px that are flagged):\n\n",
              configs.front().name.c_str());
  std::printf("| sequence | flagged | precision | wrong > 10 px | recall | hidden, not lost | median ms |\n|---|---|---|---|---|---|---|\n");
  for (const auto& r : conf_rows) std::printf("%s\n", r.c_str());
  std::printf("\nInit box shifted by (+1, +1) px, P@5:\n\n| sequence | P@5 | shifted | change |\n|---|---|---|---|\n");
  for (const auto& r : shift_rows) std::printf("%s\n", r.c_str());
  if (per_frame) {
    std::printf("\nPer frame, `%s`:\n\n| sequence | frame | error px | similarity | scale | status | why |\n"
                "|---|---|---|---|---|---|---|\n", configs.front().name.c_str());
    for (const auto& r : frame_rows) std::printf("%s\n", r.c_str());
  }
  return 0;
}
