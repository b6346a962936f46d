#include "endoservo/harness/tip_truth_message.hpp"

namespace endoservo::harness {

endoservo_lcm::tip_truth_t tipTruthMessage(const sim::Simulator& simulator, const sim::RenderTruth& truth,
                                           int64_t utime, int64_t frame_sequence) {
  const sim::SimState& st = simulator.state();
  endoservo_lcm::tip_truth_t tt{};
  tt.utime = utime;
  tt.frame_utime = utime;
  tt.frame_sequence = frame_sequence;
  tt.tip_x_px = truth.tip_px.x();
  tt.tip_y_px = truth.tip_px.y();
  tt.visible = truth.tip_visible;
  tt.tip_x_mm = st.wire.tip_mm.x();
  tt.tip_y_mm = st.wire.tip_mm.y();
  tt.tip_heading_deg = truth.tip_heading_deg;
  tt.inserted_length_mm = st.wire.inserted_mm;
  tt.tip_rotation_deg = st.wire.rotation_deg;
  tt.segment_id = st.wire.segment;
  // Inside an aneurysm dome the tip is in no branch: name the aneurysm.
  tt.segment_name =
      st.wire.aneurysm >= 0
          ? simulator.phantom().aneurysms()[static_cast<size_t>(st.wire.aneurysm)].name
          : simulator.phantom().segment(st.wire.segment).name;
  tt.proximal_force_n = st.force.true_n;
  return tt;
}

}  // namespace endoservo::harness
