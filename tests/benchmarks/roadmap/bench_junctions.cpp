// bench_junctions: the roadmap's centreline graph and the routes planned on it, against the
// generated anatomies' truth, without running the servo: for each anatomy of seeds
// first..first+n-1 at 512, 768 and 1024 px, the graph junctions with no true bifurcation near
// (spurious), the true bifurcations with no junction near (missing), and the branch ends whose
// route planned from the tip passes other bifurcations (in number or side) than the true route
// (what bench_arrival prints as "SIDES WRONG").
#include <cstdio>

#include <CLI/CLI.hpp>
#include <opencv2/imgcodecs.hpp>

#include "endoservo/core/config.hpp"
#include "junction_truth.hpp"

int main(int argc, char** argv) {
  using namespace endoservo;
  CLI::App cli{"bench_junctions: the roadmap's junctions and planned sides against generated anatomies"};
  int first = 1001, n = 20;
  bool verbose = false;
  std::string draw_dir;
  std::vector<std::string> sets;
  cli.add_option("--first-anatomy", first, "first seed");
  cli.add_option("--anatomies", n, "number of seeds");
  cli.add_flag("--verbose", verbose, "one line per thing wrong");
  cli.add_option("--draw", draw_dir, "folder to write each roadmap with its graph and the true bifurcations");
  cli.add_option("--set", sets, "servo.yaml override, e.g. roadmap.spur_max_px=40");
  CLI11_PARSE(cli, argc, argv);
  auto doc = core::ConfigDocument::load(core::defaultConfigPath("servo.yaml"));
  for (const std::string& o : sets) doc.applyOverride(o);
  const roadmap::PlannerParams params = roadmap::PlannerParams::fromConfig(doc.section("roadmap"));
  for (int size : {512, 768, 1024}) {
    int junctions = 0, spurious = 0, missing = 0, routes = 0, wrong = 0, failed = 0;
    for (int seed = first; seed < first + n; ++seed) {
      cv::Mat overlay;
      const roadmap::test::AnatomyJudgement j = roadmap::test::judgeAnatomy(static_cast<uint64_t>(seed), size, params,
                                                                             draw_dir.empty() ? nullptr : &overlay);
      if (!draw_dir.empty())
        cv::imwrite(draw_dir + "/anatomy_" + std::to_string(seed) + "_" + std::to_string(size) + ".png", overlay);
      junctions += j.true_junctions;
      spurious += static_cast<int>(j.spurious_px.size());
      missing += static_cast<int>(j.missing_px.size());
      for (const auto& r : j.routes) {
        ++routes;
        if (!r.plan_error.empty()) ++failed;
        else if (!r.rightSides()) ++wrong;
      }
      if (verbose) std::printf("%s", roadmap::test::describeWrong(j).c_str());
      std::fflush(stdout);
    }
    std::printf("%4d px, seeds %d-%d: junctions %d, spurious %d, missing %d; routes %d, sides wrong %d, plan failures %d\n",
                size, first, first + n - 1, junctions, spurious, missing, routes, wrong, failed);
  }
  return 0;
}
