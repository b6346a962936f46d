#include "endoservo/harness/main_job.hpp"

#include <sstream>

namespace endoservo::harness {

RunSettings runSettingsFromConfig(const core::ConfigDocument& sim_doc) {
  const auto c = sim_doc.section("closed_loop");
  c.checkOnlyKeys({"route", "target_before_end_mm", "duration_s", "breathing",
                   "settle_after_arrival_s", "end_after_stop_s", "operator_resumes",
                   "log_frames_every", "log_frame_encoding"});
  RunSettings r;
  r.route = c.get<std::string>("route");
  r.target_before_end_mm = c.getInRange("target_before_end_mm", 0.0, 100.0);
  r.duration_s = c.getInRange("duration_s", 0.1, 3600.0);
  r.breathing = c.get<bool>("breathing");
  r.settle_after_arrival_s = c.getInRange("settle_after_arrival_s", 0.0, 60.0);
  r.end_after_stop_s = c.getInRange("end_after_stop_s", -1.0, 3600.0);
  r.operator_resumes = c.getIntInRange("operator_resumes", 0, 1000);
  r.log_frames_every = c.getIntInRange("log_frames_every", 0, 1000);
  const std::string enc = c.get<std::string>("log_frame_encoding");
  if (enc != "raw" && enc != "jpeg") c.fail("log_frame_encoding", "must be raw or jpeg, not '" + enc + "'");
  r.log_frames_raw = enc == "raw";
  r.rates = WorldRates::fromConfig(sim_doc.section("sim"));
  return r;
}

sim::MasterScript mainJobScript(double duration_s, double press_after_s) {
  std::ostringstream yaml;
  yaml << "script:\n"
       << "  segments:\n"
       << "    - {duration_s: " << press_after_s << ", push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: false}\n"
       << "    - {duration_s: " << duration_s << ", push_mm_s: 0.0, rotate_deg_s: 0.0, deadman: true, mode: auto}\n";
  const auto doc = core::ConfigDocument::parse(yaml.str(), "<main job's operator>");
  return sim::MasterScript::fromConfig(doc.section("script"));
}

}  // namespace endoservo::harness
