// Skeleton (first commit): input checks and the API; the mean-shift follows.
#include "endoservo/tracking/asms_tracker.hpp"

#include <cmath>
#include <string>

#include "endoservo/tracking/image_view.hpp"

namespace endoservo::tracking {

struct AsmsTracker::Impl {
  TrackerParams params;
  bool initialised = false;
  int width = 0, height = 0;
  PixelFormat format = PixelFormat::kGrey8;
  TrackResult last;
};

AsmsTracker::AsmsTracker(TrackerParams params) : impl_(std::make_unique<Impl>()) {
  params.validate();
  impl_->params = params;
}
AsmsTracker::~AsmsTracker() = default;
AsmsTracker::AsmsTracker(AsmsTracker&&) noexcept = default;
AsmsTracker& AsmsTracker::operator=(AsmsTracker&&) noexcept = default;

void AsmsTracker::init(const ImageView& frame, const Box& box) {
  checkView(frame, "AsmsTracker::init frame");
  if (!std::isfinite(box.cx) || !std::isfinite(box.cy) || !std::isfinite(box.width) ||
      !std::isfinite(box.height)) {
    throw InvalidInput("AsmsTracker::init: box has a NaN or infinite value");
  }
  if (box.width <= 0 || box.height <= 0) throw InvalidInput("AsmsTracker::init: zero-size box");
  impl_->width = frame.width;
  impl_->height = frame.height;
  impl_->format = frame.format;
  impl_->last = TrackResult{box, 1.0, 1.0, TrackStatus::kTracking, 0};
  impl_->initialised = true;
}

TrackResult AsmsTracker::update(const ImageView& frame) {
  checkView(frame, "AsmsTracker::update frame");
  if (!impl_->initialised) throw InvalidInput("AsmsTracker::update before init");
  return impl_->last;
}

bool AsmsTracker::initialised() const { return impl_->initialised; }
const TrackerParams& AsmsTracker::params() const { return impl_->params; }
const TrackResult& AsmsTracker::lastResult() const { return impl_->last; }

}  // namespace endoservo::tracking
