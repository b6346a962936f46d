#include "frame_display.hpp"

#include <X11/Xlib.h>

#include <cstdlib>

#include <visp3/core/vpConfig.h>
#include <visp3/core/vpDisplay.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpImageConvert.h>
#include <visp3/core/vpRGBa.h>
#include <visp3/gui/vpDisplayX.h>

namespace endoservo::track_app {

namespace {
// Colours by their RGB values: ViSP's named colours (vpColor::green, ...) come out white on some
// X visuals (seen under Xvfb at depth 24), custom ones are drawn as given.
const vpColor kTrackingColour(0, 220, 0);
const vpColor kLowConfidenceColour(255, 150, 0);
const vpColor kLostColour(255, 0, 0);
const vpColor kTruthColour(255, 255, 0);
const vpColor kTextColour(255, 255, 255);

void drawBox(const vpImage<vpRGBa>& image, const tracking::Box& box, const vpColor& colour) {
  vpDisplay::displayRectangle(image, vpImagePoint(box.top(), box.left()), box.width, box.height,
                              colour, false, 2);
}
}  // namespace

struct FrameDisplay::Impl {
  std::string title;
  vpImage<vpRGBa> image;
  vpDisplayX display;
  bool open = false;
};

FrameDisplay::FrameDisplay(std::string title) : impl_(std::make_unique<Impl>()) {
  impl_->title = std::move(title);
  const char* name = std::getenv("DISPLAY");
  if (name == nullptr || *name == '\0') {
    throw DisplayUnavailable(
        "--display needs an X display, but DISPLAY is not set (run under an X session, with "
        "ssh -X, or under xvfb-run; or leave out --display)");
  }
  // Ask Xlib first: ViSP's own failure on a missing server is an abort-like exception with a
  // less helpful text.
  Display* probe = XOpenDisplay(name);
  if (probe == nullptr) {
    throw DisplayUnavailable(std::string("--display: cannot connect to the X display '") + name +
                             "' (is the X server running and may this user use it?)");
  }
  XCloseDisplay(probe);
}

FrameDisplay::~FrameDisplay() {
  if (impl_ && impl_->open) vpDisplay::close(impl_->image);
}

void FrameDisplay::show(const cv::Mat& frame, const tracking::TrackResult& result,
                        const std::optional<tracking::Box>& truth, int frame_index) {
  if (frame.channels() == 1) {
    vpImage<unsigned char> grey;
    vpImageConvert::convert(frame, grey);
    vpImageConvert::convert(grey, impl_->image);
  } else {
    vpImageConvert::convert(frame, impl_->image);
  }
  if (!impl_->open) {
    impl_->display.init(impl_->image, 0, 0, impl_->title);
    impl_->open = true;
  }
  vpDisplay::display(impl_->image);
  if (truth) drawBox(impl_->image, *truth, kTruthColour);
  const vpColor colour = result.status == tracking::TrackStatus::kTracking        ? kTrackingColour
                         : result.status == tracking::TrackStatus::kLowConfidence ? kLowConfidenceColour
                                                                                 : kLostColour;
  drawBox(impl_->image, result.box, colour);
  char text[128];
  std::snprintf(text, sizeof text, "frame %d  %s  similarity %.2f  scale %.2f", frame_index + 1,
                tracking::toString(result.status), result.similarity, result.scale);
  vpDisplay::displayText(impl_->image, 15, 10, text, kTextColour);
  // The tracker's reason for the status (how the fix was found, or which candidate it refused).
  if (result.status_text != nullptr && *result.status_text != '\0')
    vpDisplay::displayText(impl_->image, 30, 10, result.status_text, kTextColour);
  vpDisplay::flush(impl_->image);
}

}  // namespace endoservo::track_app
