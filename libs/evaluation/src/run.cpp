#include "endoservo/evaluation/run.hpp"

#include <chrono>

#include "endoservo/evaluation/box_io.hpp"
#include "endoservo/evaluation/errors.hpp"
#include "endoservo/tracking/image_view.hpp"

namespace endoservo::evaluation {

std::vector<tracking::Box> TrackedRun::boxes() const {
  std::vector<tracking::Box> out;
  out.reserve(results.size());
  for (const auto& r : results) out.push_back(r.box);
  return out;
}

TrackedRun trackFrames(FrameSource& frames, const tracking::Box& initial_box,
                       const BoxSource& box_source, const tracking::TrackerParams& params,
                       const FrameObserver& observer, int max_frames) {
  TrackedRun run;
  cv::Mat frame;
  if (!frames.next(frame)) {
    throw MissingInput(frames.currentName(), 0, "sequence has no frame to start from");
  }
  run.frame_size = frame.size();
  checkBoxInsideImage(initial_box, frame.cols, frame.rows, box_source.file, box_source.line);

  tracking::AsmsTracker tracker(params);
  tracker.init(tracking::viewOf(frame), initial_box);
  tracking::TrackResult first;
  first.box = initial_box;
  first.similarity = 1.0;
  first.status = tracking::TrackStatus::kTracking;
  run.results.push_back(first);
  if (observer) observer(0, frame, first);

  if (frames.frameCount() > 0) {
    run.results.reserve(static_cast<size_t>(frames.frameCount()));
    run.update_ms.reserve(static_cast<size_t>(frames.frameCount()));
  }
  while ((max_frames < 0 || static_cast<int>(run.results.size()) < max_frames) && frames.next(frame)) {
    const tracking::ImageView view = tracking::viewOf(frame);
    const auto start = std::chrono::steady_clock::now();
    const tracking::TrackResult result = tracker.update(view);
    const auto stop = std::chrono::steady_clock::now();
    run.update_ms.push_back(std::chrono::duration<double, std::milli>(stop - start).count());
    run.results.push_back(result);
    if (observer) observer(static_cast<int>(run.results.size()) - 1, frame, result);
  }
  return run;
}

void checkGroundTruthFits(const std::vector<tracking::Box>& truth, const std::string& file,
                          const cv::Size& frame_size) {
  for (size_t i = 0; i < truth.size(); ++i) {
    const int line = static_cast<int>(i) + 1;
    if (i == 0) {
      checkBoxInsideImage(truth[i], frame_size.width, frame_size.height, file, line);
    } else {
      checkBoxOverlapsImage(truth[i], frame_size.width, frame_size.height, file, line);
    }
  }
}

}  // namespace endoservo::evaluation
