#include "servo_display.hpp"

#include <X11/Xlib.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <sstream>

#include <opencv2/imgproc.hpp>
#include <visp3/core/vpDisplay.h>
#include <visp3/core/vpImage.h>
#include <visp3/gui/vpDisplayX.h>

namespace endoservo::control {

namespace {
constexpr int kPanelWidth = 330;     ///< px: room for "reason: ..." lines of ~45 characters
constexpr int kPanelMinHeight = 480; ///< px: every line of the panel fits, wrapped texts too
constexpr int kLine = 18;            ///< px per text line
constexpr int kMargin = 12;
constexpr size_t kPanelChars = 44;  ///< characters of a panel line that fit in kPanelWidth
constexpr int kLinesAboveTrack = 7;  ///< the panel's lines between the force bar and the track's

vpColor colour(const unsigned char (&c)[3]) { return vpColor(c[0], c[1], c[2]); }

std::string fixed(double v, int digits) {
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(digits);
  s << v;
  return s.str();
}
}  // namespace

ViewSettings ViewSettings::fromConfig(const core::ConfigNode& s) {
  s.checkOnlyKeys({"calibration_length_mm"});
  ViewSettings v;
  v.calibration_length_mm = s.getInRange("calibration_length_mm", 0.0, 500.0);
  return v;
}

int PanelLayout::barX(double force_n) const {
  const double f = std::clamp(std::fabs(force_n) / bar_full_scale_n, 0.0, 1.0);
  return bar_left + static_cast<int>(std::lround(f * (bar_width - 1)));
}

PanelLayout panelLayout(int frame_width, int frame_height, const supervisor::Limits& limits) {
  PanelLayout p;
  p.panel_left = frame_width;
  p.width = frame_width + kPanelWidth;
  p.height = std::max(frame_height, kPanelMinHeight);
  p.bar_left = p.panel_left + kMargin;
  p.bar_top = kMargin + 3 * kLine;
  p.bar_width = kPanelWidth - 2 * kMargin;
  p.bar_height = 16;
  // The hard limit at 3/4 of the bar: the reading above it stays visible.
  p.bar_full_scale_n = limits.force_hard_limit_n / 0.75;
  p.warning_x = p.barX(limits.force_warning_n);
  p.hard_limit_x = p.barX(limits.force_hard_limit_n);
  // Below the bar: a blank line, then force, push, its command, rotation, its command, speed
  // scale and link (kLinesAboveTrack lines).
  p.track_line_y = p.bar_top + p.bar_height + 8 + kLine + kLinesAboveTrack * kLine;
  p.text_left = p.panel_left + kMargin;
  return p;
}

struct ServoDisplay::Impl {
  explicit Impl(double calibration_length_mm) : calibration(calibration_length_mm) {}
  std::string title;
  LengthCalibration calibration;
  vpImage<unsigned char> image;
  vpDisplayX display;
  bool open = false;
  std::optional<vpImagePoint> press;  ///< where the left button went down (frame pixels)
};

ServoDisplay::ServoDisplay(std::string title, const ViewSettings& settings)
    : impl_(std::make_unique<Impl>(settings.calibration_length_mm)) {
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
  ViewSnapshot snap;
  fillSnapshot(snap, loop, frame, route ? *route : servo::Route{});
  return show(snap);
}

namespace {

/// The route, its target, the tracked box and the servo's aim point, on the frame.
void drawOnFrame(vpImage<unsigned char>& image, const ViewSnapshot& snap, const LengthCalibration& calibration) {
  const servo::Route& route = snap.route;
  if (!route.empty()) {
    const auto& pts = route.points();
    for (size_t i = 1; i < pts.size(); ++i)
      vpDisplay::displayLine(image, vpImagePoint(pts[i - 1].y(), pts[i - 1].x()), vpImagePoint(pts[i].y(), pts[i].x()),
                             colour(view_colour::kRoute), 1);
    vpDisplay::displayCross(image, vpImagePoint(route.target().y(), route.target().x()), 15,
                            colour(view_colour::kTarget), 2);
  }
  if (const auto& t = snap.track) {
    const vpColor c = t->status == tracking::TrackStatus::kTracking ? colour(view_colour::kTracked) : vpColor::orange;
    vpDisplay::displayRectangle(image, vpImagePoint(t->box.top(), t->box.left()), t->box.width, t->box.height, c,
                                false, 2);
  }
  if (!route.empty())
    vpDisplay::displayCross(image, vpImagePoint(snap.next_point_px.y(), snap.next_point_px.x()), 8, vpColor::yellow, 1);
  if (const auto& end = calibration.firstEnd())
    vpDisplay::displayCross(image, vpImagePoint(end->y(), end->x()), 11, colour(view_colour::kCalibration), 2);
}

/// The force bar: outline, fill up to |force|, the warning and hard-limit marks.
void drawForceBar(vpImage<unsigned char>& image, const ViewSnapshot& snap, const PanelLayout& lay) {
  const supervisor::Limits& limits = snap.limits;
  const auto& force = snap.force;
  const double f = force ? force->proximal_force_n : 0.0;
  const bool force_ok = force && force->status == endoservo_lcm::force_reading_t::STATUS_OK;
  const vpColor fill = !force_ok ? vpColor::gray
                       : std::fabs(f) >= limits.force_hard_limit_n ? vpColor::red
                       : std::fabs(f) >= limits.force_warning_n    ? vpColor::orange
                                                                   : vpColor::green;
  const int fill_w = lay.barX(f) - lay.bar_left;
  if (force && fill_w > 0)
    vpDisplay::displayRectangle(image, vpImagePoint(lay.bar_top + 2, lay.bar_left), fill_w, lay.bar_height - 4, fill, true);
  vpDisplay::displayRectangle(image, vpImagePoint(lay.bar_top, lay.bar_left), lay.bar_width, lay.bar_height,
                              vpColor::white, false, 1);
  for (const auto& [mx, c] : {std::make_pair(lay.warning_x, colour(view_colour::kWarningMark)),
                              std::make_pair(lay.hard_limit_x, colour(view_colour::kHardLimitMark))})
    vpDisplay::displayLine(image, vpImagePoint(lay.bar_top - 4, mx), vpImagePoint(lay.bar_top + lay.bar_height + 4, mx), c, 2);
}

/// The image scale in use and the servo's error in px and, when the scale is known, in mm.
std::string scaleLine(const ViewSnapshot& snap) {
  if (!(snap.pixel_spacing_mm > 0)) return "scale unknown (c: calibrate)";
  return "scale " + fixed(snap.pixel_spacing_mm, 4) + " mm/px" + (snap.pixel_spacing_calibrated ? " (calibrated)" : "");
}
std::string servoLine(const ViewSnapshot& snap) {
  std::string s = std::string("servo ") + servo::toString(snap.servo_phase) + "  error " + fixed(snap.target_error_px, 1) + " px";
  if (snap.pixel_spacing_mm > 0 && snap.target_error_px >= 0)
    s += " " + fixed(snap.target_error_px * snap.pixel_spacing_mm, 2) + " mm";
  return s;
}

/// The status panel right of the frame.
void drawPanel(vpImage<unsigned char>& image, const ViewSnapshot& snap, const PanelLayout& lay,
               const LengthCalibration& calibration) {
  const supervisor::Limits& limits = snap.limits;
  const int x = lay.text_left;
  int row = kMargin + 10;
  auto line = [&](const std::string& text, const vpColor& c) {
    vpDisplay::displayText(image, row, x, text, c);
    row += kLine;
  };
  const bool stopped = snap.state == supervisor::State::kFault || snap.state == supervisor::State::kEStop;
  line(std::string("state: ") + supervisor::toString(snap.state), stopped ? vpColor::red : vpColor::green);
  std::string reason = std::string(supervisor::toString(snap.reason));
  if (!snap.reason_text.empty()) reason += ": " + snap.reason_text;
  if (reason.size() > 44) reason = reason.substr(0, 41) + "...";
  line("reason: " + reason, vpColor::white);
  drawForceBar(image, snap, lay);
  row = lay.bar_top + lay.bar_height + 8 + kLine;
  const auto& force = snap.force;
  const bool force_ok = force && force->status == endoservo_lcm::force_reading_t::STATUS_OK;
  line("force " + (force ? fixed(force->proximal_force_n, 2) + " N" + (force_ok ? "" : " (sensor not ok)") : std::string("-- (no reading)")) +
           "  warn " + fixed(limits.force_warning_n, 1) + "  limit " + fixed(limits.force_hard_limit_n, 1),
       vpColor::white);
  const axes::SlaveState& s = snap.slave;
  line("push " + fixed(s.push_pull.position, 2) + " mm  " + fixed(s.push_pull.velocity, 2) + " mm/s", vpColor::white);
  line("  commanded " + fixed(snap.command_push_mm_s, 2) + " mm/s", vpColor::white);
  line("rot " + fixed(s.rotation.position, 1) + " deg  " + fixed(s.rotation.velocity, 1) + " deg/s", vpColor::white);
  line("  commanded " + fixed(snap.command_rotation_deg_s, 1) + " deg/s", vpColor::white);
  line("speed scale " + fixed(snap.speed_scale, 2), vpColor::white);
  line(control::linkLine(snap), snap.link_grade == supervisor::LinkGrade::kLate      ? vpColor::red
                                : snap.link_grade == supervisor::LinkGrade::kWarning ? vpColor::orange
                                                                                     : vpColor::white);
  // The track's status and why (a candidate refused as off the route, say), wrapped whole.
  row = lay.track_line_y;
  const std::string track = control::trackLine(snap);
  const bool tracked = snap.track && snap.track->status == tracking::TrackStatus::kTracking;
  const bool lost = !snap.track || snap.track->status == tracking::TrackStatus::kLost;
  for (size_t at = 0; at < track.size(); at += kPanelChars)
    line((at == 0 ? "" : "  ") + track.substr(at, kPanelChars), tracked ? vpColor::white : lost ? vpColor::red : vpColor::orange);
  line(servoLine(snap), vpColor::white);
  line(scaleLine(snap), vpColor::white);
  const std::string& said = calibration.message();
  for (size_t at = 0; at < said.size(); at += kPanelChars)
    line((at == 0 ? "" : "  ") + said.substr(at, kPanelChars), colour(view_colour::kCalibration));
  if (!snap.route_status.empty()) {
    // A rejected target (a plan that failed) in red, at once, with its reason in full.
    const bool rejected = snap.route_status.rfind("target rejected", 0) == 0;
    for (size_t at = 0; at < snap.route_status.size(); at += kPanelChars)
      line((at == 0 ? "route: " : "  ") + snap.route_status.substr(at, kPanelChars), rejected ? vpColor::red : vpColor::white);
  }
  row += kLine / 2;
  line("drag: mark the tip", vpColor::cyan);
  line(calibration.active() ? "click: an end of the known length" : "click: set the target", vpColor::cyan);
  line("c: calibrate the scale", vpColor::cyan);
  line("e or space: E-STOP", vpColor::red);
}

}  // namespace

/// What the operator did: a drag is a box, a click a target (or a calibration end while
/// calibrating), 'e' or space an e-stop, 'c' starts or cancels a calibration.
DisplayEvents ServoDisplay::takeOperatorInput(const cv::Size& frame_size) {
  DisplayEvents events;
  Impl& d = *impl_;
  vpImagePoint ip;
  vpMouseButton::vpMouseButtonType button;
  auto inFrame = [&](const vpImagePoint& p) {
    return p.get_u() >= 0 && p.get_u() < frame_size.width && p.get_v() >= 0 && p.get_v() < frame_size.height;
  };
  if (vpDisplay::getClick(d.image, ip, button, false) && button == vpMouseButton::button1 && inFrame(ip)) d.press = ip;
  if (d.press && vpDisplay::getClickUp(d.image, ip, button, false) && button == vpMouseButton::button1) {
    const vpImagePoint a = *d.press;
    d.press.reset();
    const double u = std::clamp(ip.get_u(), 0.0, frame_size.width - 1.0), v = std::clamp(ip.get_v(), 0.0, frame_size.height - 1.0);
    const double w = std::fabs(u - a.get_u()), h = std::fabs(v - a.get_v());
    if (w >= 3 && h >= 3) {
      events.box = tracking::Box::fromCorner(std::min(a.get_u(), u), std::min(a.get_v(), v), w, h);
    } else if (d.calibration.active()) {
      events.calibration = d.calibration.click(servo::PointPx(u, v));
    } else {
      events.target = servo::PointPx(u, v);
    }
  }
  std::string key;
  while (vpDisplay::getKeyboardEvent(d.image, key, false)) {
    if (key == "e" || key == "E" || key == " ") events.estop = true;
    if (key == "c" || key == "C") {
      if (d.calibration.active()) d.calibration.cancel();
      else d.calibration.begin();
    }
    if (key == "Escape") d.calibration.cancel();
  }
  return events;
}

DisplayEvents ServoDisplay::show(const ViewSnapshot& snap) {
  Impl& d = *impl_;
  const cv::Mat& frame = snap.frame;
  const PanelLayout lay = panelLayout(frame.cols, frame.rows, snap.limits);
  if (!d.open) d.image.resize(static_cast<unsigned>(lay.height), static_cast<unsigned>(lay.width), 40);
  // The frame at the top left (grey; the green channel of a colour frame), the panel dark.
  cv::Mat canvas(lay.height, lay.width, CV_8UC1, d.image.bitmap);
  canvas.setTo(40);
  cv::Mat grey;
  if (frame.channels() == 1) grey = frame;
  else cv::extractChannel(frame, grey, 1);
  grey.copyTo(canvas(cv::Rect(0, 0, frame.cols, frame.rows)));
  if (!d.open) {
    d.display.init(d.image, 0, 0, d.title);
    d.open = true;
  }
  vpDisplay::display(d.image);
  drawOnFrame(d.image, snap, d.calibration);
  drawPanel(d.image, snap, lay, d.calibration);
  const DisplayEvents events = takeOperatorInput(frame.size());
  vpDisplay::flush(d.image);
  return events;
}

}  // namespace endoservo::control
