#include "servo_display.hpp"

#include <X11/Xlib.h>

#include <cmath>
#include <cstdlib>
#include <sstream>

#include <visp3/core/vpDisplay.h>
#include <visp3/core/vpImage.h>
#include <visp3/core/vpImageConvert.h>
#include <visp3/gui/vpDisplayX.h>

namespace endoservo::control {

struct ServoDisplay::Impl {
  std::string title;
  vpImage<unsigned char> image;
  vpDisplayX display;
  bool open = false;
  std::optional<vpImagePoint> press;  ///< where the left button went down
};

ServoDisplay::ServoDisplay(std::string title) : impl_(std::make_unique<Impl>()) {
  impl_->title = std::move(title);
  const char* name = std::getenv("DISPLAY");
  if (name == nullptr || *name == '\0')
    throw DisplayUnavailable("--display needs an X display, but DISPLAY is not set");
  Display* probe = XOpenDisplay(name);
  if (probe == nullptr)
    throw DisplayUnavailable(std::string("--display: cannot connect to the X display '") + name + "'");
  XCloseDisplay(probe);
}

ServoDisplay::~ServoDisplay() {
  if (impl_ && impl_->open) vpDisplay::close(impl_->image);
}

DisplayEvents ServoDisplay::show(const cv::Mat& frame, const ControlLoop& loop, const servo::Route* route) {
  DisplayEvents events;
  Impl& d = *impl_;
  if (frame.channels() == 1) {
    vpImageConvert::convert(frame, d.image);
  } else {
    cv::Mat grey;
    cv::Mat channels[3];
    cv::split(frame, channels);
    vpImageConvert::convert(channels[1], d.image);
  }
  if (!d.open) {
    d.display.init(d.image, 0, 0, d.title);
    d.open = true;
  }
  vpDisplay::display(d.image);
  if (route && !route->empty()) {
    const auto& pts = route->points();
    for (size_t i = 1; i < pts.size(); ++i)
      vpDisplay::displayLine(d.image, vpImagePoint(pts[i - 1].y(), pts[i - 1].x()),
                             vpImagePoint(pts[i].y(), pts[i].x()), vpColor::cyan, 1);
    vpDisplay::displayCross(d.image, vpImagePoint(route->target().y(), route->target().x()), 15,
                            vpColor::red, 2);
  }
  if (auto t = loop.lastTrack()) {
    const vpColor c = t->status == tracking::TrackStatus::kTracking ? vpColor::green : vpColor::orange;
    vpDisplay::displayRectangle(d.image, vpImagePoint(t->box.top(), t->box.left()), t->box.width,
                                t->box.height, c, false, 2);
  }
  const auto& out = loop.lastServoOutput();
  vpDisplay::displayCross(d.image, vpImagePoint(out.next_point_px.y(), out.next_point_px.x()), 8,
                          vpColor::yellow, 1);
  std::ostringstream os;
  os.precision(3);
  os << "state " << supervisor::toString(loop.state()) << " (" << supervisor::toString(loop.supervisor().lastReason())
     << ")  servo " << servo::toString(out.phase) << "  error " << out.target_error_px << " px";
  vpDisplay::displayText(d.image, 20, 10, os.str(), vpColor::red);
  std::ostringstream os2;
  os2.precision(3);
  os2 << "push " << loop.lastCommand().push_mm_s << " mm/s  rot " << loop.lastCommand().rotation_deg_s
      << " deg/s  speed scale " << loop.lastCommand().speed_scale;
  vpDisplay::displayText(d.image, 40, 10, os2.str(), vpColor::red);
  if (!loop.samples().empty()) {
    std::ostringstream os3;
    os3.precision(3);
    os3 << "force " << loop.samples().back().force_n << " N";
    vpDisplay::displayText(d.image, 60, 10, os3.str(), vpColor::red);
  }
  vpDisplay::displayText(d.image, 80, 10, "drag: mark the tip   click: set the target", vpColor::blue);
  vpImagePoint ip;
  vpMouseButton::vpMouseButtonType button;
  if (vpDisplay::getClick(d.image, ip, button, false) && button == vpMouseButton::button1) d.press = ip;
  if (d.press && vpDisplay::getClickUp(d.image, ip, button, false) && button == vpMouseButton::button1) {
    const vpImagePoint a = *d.press;
    d.press.reset();
    const double w = std::fabs(ip.get_u() - a.get_u()), h = std::fabs(ip.get_v() - a.get_v());
    if (w >= 3 && h >= 3) {
      events.box = tracking::Box::fromCorner(std::min(a.get_u(), ip.get_u()), std::min(a.get_v(), ip.get_v()), w, h);
    } else {
      events.target = servo::PointPx(ip.get_u(), ip.get_v());
    }
  }
  vpDisplay::flush(d.image);
  return events;
}

}  // namespace endoservo::control
