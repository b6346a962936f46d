// The servo app's live view in a real X server (Xvfb started here), operated with xdotool as an
// operator would: dragging a box initialises the tracker on that box, a click sets the target,
// the 'e' key is an e-stop. Screenshots (XGetImage of the root window) check that the box, the
// route, the target, the panel's force-bar marks and its track line are drawn at their pixels.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <memory>
#include <string>
#include <thread>

#include <opencv2/imgproc.hpp>

#include "endoservo/control/control_loop.hpp"
#include "endoservo/control/replay_axes.hpp"
#include "endoservo/core/clock.hpp"
#include "endoservo/tracking/image_view.hpp"
#include "servo_display.hpp"

// Xlib last: its macros (None, Success, Status) clash with gtest and Eigen.
#include <X11/Xlib.h>
#include <X11/Xutil.h>

using namespace endoservo;
using namespace std::chrono_literals;

namespace {

const char* kTitle = "endoservo-servo live view test";

/// Xvfb on a display number of its own, killed at the end.
class Xvfb {
 public:
  Xvfb() {
    display_ = ":" + std::to_string(90 + getpid() % 100);
    pid_ = fork();
    if (pid_ == 0) {
      execlp("Xvfb", "Xvfb", display_.c_str(), "-screen", "0", "1024x768x24", "-nolisten", "tcp", nullptr);
      _exit(127);
    }
    for (int i = 0; i < 100 && !dpy_; ++i) {
      std::this_thread::sleep_for(100ms);
      int st = 0;
      if (waitpid(pid_, &st, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      dpy_ = XOpenDisplay(display_.c_str());
    }
    if (dpy_) setenv("DISPLAY", display_.c_str(), 1);
  }
  ~Xvfb() {
    if (dpy_) XCloseDisplay(dpy_);
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      waitpid(pid_, nullptr, 0);
    }
  }
  Display* dpy() const { return dpy_; }
  const std::string& name() const { return display_; }

 private:
  std::string display_;
  pid_t pid_ = -1;
  Display* dpy_ = nullptr;
};

struct Rgb {
  int r = 0, g = 0, b = 0;
  bool is(const unsigned char (&c)[3]) const { return r == c[0] && g == c[1] && b == c[2]; }
};

/// The screen's pixel at (x, y) (window coordinates + origin).
class Screenshot {
 public:
  explicit Screenshot(Display* dpy) : dpy_(dpy) {
    const Window root = DefaultRootWindow(dpy);
    XWindowAttributes a;
    XGetWindowAttributes(dpy, root, &a);
    img_ = XGetImage(dpy, root, 0, 0, static_cast<unsigned>(a.width), static_cast<unsigned>(a.height), AllPlanes, ZPixmap);
  }
  ~Screenshot() {
    if (img_) XDestroyImage(img_);
  }
  Rgb at(int x, int y) const {
    const unsigned long p = XGetPixel(img_, x, y);
    return {static_cast<int>((p >> 16) & 0xFF), static_cast<int>((p >> 8) & 0xFF), static_cast<int>(p & 0xFF)};
  }
  /// Any pixel of colour c within `radius` of (x, y).
  bool near(int x, int y, const unsigned char (&c)[3], int radius = 2) const {
    for (int dy = -radius; dy <= radius; ++dy)
      for (int dx = -radius; dx <= radius; ++dx)
        if (at(x + dx, y + dy).is(c)) return true;
    return false;
  }

 private:
  Display* dpy_;
  XImage* img_ = nullptr;
};

int run(const std::string& cmd) { return std::system(cmd.c_str()); }

/// The window's origin on the screen, from xdotool (the view has no window manager here).
bool windowOrigin(const std::string& display, int* x, int* y) {
  const std::string cmd = "DISPLAY=" + display + " xdotool search --name '" + kTitle + "' getwindowgeometry --shell 2>/dev/null";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return false;
  char line[128];
  bool gx = false, gy = false;
  while (fgets(line, sizeof line, p)) {
    if (std::sscanf(line, "X=%d", x) == 1) gx = true;
    if (std::sscanf(line, "Y=%d", y) == 1) gy = true;
  }
  pclose(p);
  return gx && gy;
}

struct NullSink : control::OutputSink {};

class LiveViewTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_EQ(run("command -v Xvfb >/dev/null && command -v xdotool >/dev/null"), 0)
        << "this test needs Xvfb and xdotool (scripts/install-deps.sh installs xvfb and xdotool)";
    xvfb_ = std::make_unique<Xvfb>();
    ASSERT_NE(xvfb_->dpy(), nullptr) << "Xvfb did not start on " << xvfb_->name();
    auto load = [](const char* f) { return core::ConfigDocument::load(core::defaultConfigPath(f)); };
    limits_ = supervisor::Limits::fromConfig(load("supervisor.yaml").section("supervisor"));
    loop_ = std::make_unique<control::ControlLoop>(
        control::LoopConfig::fromConfig(load("servo.yaml").section("servo_app")), limits_,
        servo::ServoParams::fromConfig(load("servo.yaml").section("servo")),
        tracking::TrackerParams::fromConfig(load("tracker.yaml").section("tracker")), axes_, sink_,
        [] { return core::wallUtime(); });
    // A grey frame with a bright tip at (100, 120) at the end of a line from the left.
    frame_ = cv::Mat(240, 320, CV_8UC1, cv::Scalar(90));
    cv::line(frame_, {20, 120}, {100, 120}, cv::Scalar(220), 3);
    cv::circle(frame_, {100, 120}, 4, cv::Scalar(250), -1);
    route_ = servo::Route::through({{100, 120}, {200, 120}, {260, 60}}, 3.0);
    loop_->setRoute(route_);
    endoservo_lcm::force_reading_t f{};
    f.proximal_force_n = 0.4;
    loop_->onForce(f, core::monotonicUtime());
    view_ = std::make_unique<control::ServoDisplay>(kTitle);
    showFor(300ms);
    ASSERT_TRUE(windowOrigin(xvfb_->name(), &ox_, &oy_)) << "xdotool does not find the window '" << kTitle << "'";
  }

  /// Shows frames (and steps the loop) for `d`, handling the operator's events as the app does;
  /// stops early when `until` is true.
  void showFor(std::chrono::milliseconds d, const std::function<bool()>& until = {}) {
    const auto end = std::chrono::steady_clock::now() + d;
    while (std::chrono::steady_clock::now() < end) {
      const control::DisplayEvents ev = view_->show(frame_, *loop_, &loop_->servo().route());
      if (ev.box) {
        box_ = ev.box;
        loop_->onTrackerInit(*ev.box);
      }
      if (ev.target) {
        target_ = ev.target;
        endoservo_lcm::target_t t{};
        t.x_px = ev.target->x();
        t.y_px = ev.target->y();
        t.tolerance_px = 3.0;
        loop_->onTarget(t);
      }
      if (ev.estop) loop_->requestEStop();
      const int64_t now = core::monotonicUtime();
      loop_->onFrame(tracking::viewOf(frame_), core::wallUtime(), seq_++, now);
      loop_->step(now);
      if (until && until()) break;
      std::this_thread::sleep_for(20ms);
    }
    // One more frame so that the screen shows the latest state.
    view_->show(frame_, *loop_, &loop_->servo().route());
    XSync(xvfb_->dpy(), False);
    std::this_thread::sleep_for(50ms);
  }
  std::string xdo(const std::string& args) { return "DISPLAY=" + xvfb_->name() + " xdotool " + args; }
  std::string at(int x, int y) { return std::to_string(ox_ + x) + " " + std::to_string(oy_ + y); }

  std::unique_ptr<Xvfb> xvfb_;
  supervisor::Limits limits_;
  control::ReplayAxes axes_;  // the view needs a slave, not motion: its state stays as recorded (none)
  NullSink sink_;
  std::unique_ptr<control::ControlLoop> loop_;
  std::unique_ptr<control::ServoDisplay> view_;
  cv::Mat frame_;
  servo::Route route_;
  int ox_ = 0, oy_ = 0;
  int64_t seq_ = 0;
  std::optional<tracking::Box> box_;
  std::optional<servo::PointPx> target_;
};

}  // namespace

TEST_F(LiveViewTest, RouteTargetAndForceBarMarksAreDrawnAtTheirPixels) {
  Screenshot shot(xvfb_->dpy());
  using namespace control::view_colour;
  EXPECT_TRUE(shot.near(ox_ + 150, oy_ + 120, kRoute)) << "route segment (100,120)-(200,120)";
  EXPECT_TRUE(shot.near(ox_ + 230, oy_ + 90, kRoute)) << "route segment (200,120)-(260,60)";
  EXPECT_TRUE(shot.near(ox_ + 260 + 5, oy_ + 60, kTarget)) << "target cross at (260, 60)";
  EXPECT_TRUE(shot.near(ox_ + 260, oy_ + 60 - 5, kTarget));
  EXPECT_FALSE(shot.near(ox_ + 60, oy_ + 200, kRoute, 3)) << "nothing drawn where the route is not";
  const control::PanelLayout lay = control::panelLayout(frame_.cols, frame_.rows, limits_);
  EXPECT_TRUE(shot.near(ox_ + lay.warning_x, oy_ + lay.bar_top - 2, kWarningMark, 1)) << "warning mark";
  EXPECT_TRUE(shot.near(ox_ + lay.hard_limit_x, oy_ + lay.bar_top - 2, kHardLimitMark, 1)) << "hard-limit mark";
  EXPECT_GT(lay.hard_limit_x, lay.warning_x);
  // The 0.4 N reading fills the bar (green, below the warning) up to its place, not beyond.
  const Rgb inside = shot.at(ox_ + lay.barX(0.2), oy_ + lay.bar_top + lay.bar_height / 2);
  EXPECT_EQ(inside.g, 255) << "fill below the warning is green";
  const Rgb beyond = shot.at(ox_ + (lay.barX(0.4) + lay.warning_x) / 2, oy_ + lay.bar_top + lay.bar_height / 2);
  EXPECT_NE(beyond.g, 255) << "no fill beyond the reading";
}

/// Pixels of colour c in the panel's text line drawn at row `y` (ViSP draws text above its row).
int pixelsOnLine(const Screenshot& shot, int ox, int oy, const control::PanelLayout& lay, int y,
                 const unsigned char (&c)[3]) {
  int n = 0;
  for (int dy = -12; dy <= 3; ++dy)
    for (int dx = 0; dx < lay.width - lay.text_left; ++dx)
      if (shot.at(ox + lay.text_left + dx, oy + y + dy).is(c)) ++n;
  return n;
}

TEST_F(LiveViewTest, ThePanelsTrackLineIsRedWithoutATrackAndNotOnceTracked) {
  constexpr unsigned char kRed[3] = {255, 0, 0};
  const control::PanelLayout lay = control::panelLayout(frame_.cols, frame_.rows, limits_);
  {
    Screenshot shot(xvfb_->dpy());
    EXPECT_GT(pixelsOnLine(shot, ox_, oy_, lay, lay.track_line_y, kRed), 20)
        << "no box yet: the track line says so in red";
  }
  loop_->onTrackerInit(tracking::Box{100.0, 120.0, 24.0, 24.0});
  showFor(300ms);
  ASSERT_TRUE(loop_->lastTrack().has_value());
  ASSERT_EQ(loop_->lastTrack()->status, tracking::TrackStatus::kTracking) << loop_->lastTrack()->status_text;
  Screenshot shot(xvfb_->dpy());
  EXPECT_EQ(pixelsOnLine(shot, ox_, oy_, lay, lay.track_line_y, kRed), 0) << "tracked: the line is not red";
  // The text is drawn there, white: the status and the tracker's reason.
  constexpr unsigned char kWhite[3] = {255, 255, 255};
  EXPECT_GT(pixelsOnLine(shot, ox_, oy_, lay, lay.track_line_y, kWhite), 20) << "no text on the track line";
}

TEST_F(LiveViewTest, DraggingABoxInitialisesTheTrackerOnIt) {
  ASSERT_FALSE(loop_->lastTrack().has_value());
  ASSERT_EQ(run(xdo("mousemove " + at(90, 110) + " mousedown 1 mousemove " + at(100, 120) + " mousemove " +
                    at(110, 130) + " mouseup 1")),
            0);
  showFor(5s, [&] { return loop_->lastTrack().has_value(); });
  ASSERT_TRUE(box_.has_value()) << "no box from the drag";
  EXPECT_NEAR(box_->left(), 90, 1.0);
  EXPECT_NEAR(box_->top(), 110, 1.0);
  EXPECT_NEAR(box_->width, 20, 1.0);
  EXPECT_NEAR(box_->height, 20, 1.0);
  ASSERT_TRUE(loop_->lastTrack().has_value()) << "the tracker was not initialised";
  EXPECT_NEAR(loop_->lastTrack()->box.cx, 100, 3.0);
  EXPECT_NEAR(loop_->lastTrack()->box.cy, 120, 3.0);
  Screenshot shot(xvfb_->dpy());
  const tracking::Box b = loop_->lastTrack()->box;
  ASSERT_EQ(loop_->lastTrack()->status, tracking::TrackStatus::kTracking) << "a tracked box is drawn green";
  const auto& c = control::view_colour::kTracked;
  EXPECT_TRUE(shot.near(ox_ + static_cast<int>(b.cx), oy_ + static_cast<int>(b.top()), c)) << "box top edge";
  EXPECT_TRUE(shot.near(ox_ + static_cast<int>(b.left()), oy_ + static_cast<int>(b.cy), c)) << "box left edge";
}

TEST_F(LiveViewTest, AClickSetsTheTarget) {
  ASSERT_EQ(run(xdo("mousemove " + at(200, 80) + " click 1")), 0);
  showFor(5s, [&] { return target_.has_value(); });
  ASSERT_TRUE(target_.has_value()) << "no target from the click";
  EXPECT_NEAR(target_->x(), 200, 1.0);
  EXPECT_NEAR(target_->y(), 80, 1.0);
  EXPECT_NEAR(loop_->servo().route().target().x(), 200, 1.0);
  Screenshot shot(xvfb_->dpy());
  EXPECT_TRUE(shot.near(ox_ + 200 + 5, oy_ + 80, control::view_colour::kTarget)) << "the new target's cross";
  // A click on the panel is nobody's target.
  target_.reset();
  ASSERT_EQ(run(xdo("mousemove " + at(frame_.cols + 100, 200) + " click 1")), 0);
  showFor(1s);
  EXPECT_FALSE(target_.has_value());
}

TEST_F(LiveViewTest, TheEKeyIsAnEStop) {
  ASSERT_NE(loop_->state(), supervisor::State::kEStop);
  ASSERT_EQ(run(xdo("mousemove " + at(160, 200) + " key e")), 0);
  showFor(5s, [&] { return loop_->state() == supervisor::State::kEStop; });
  EXPECT_EQ(loop_->state(), supervisor::State::kEStop);
  EXPECT_EQ(loop_->supervisor().lastReason(), supervisor::Reason::kEStopPressed);
}

TEST_F(LiveViewTest, CKeyThenTwoClicksCalibrateTheScaleWithoutSettingATarget) {
  // The view was made with the shipped settings' known length (10 mm) unless the config says
  // otherwise: read it as the app does.
  const control::ViewSettings settings = control::ViewSettings::fromConfig(
      core::ConfigDocument::load(core::defaultConfigPath("servo.yaml")).section("live_view"));
  ASSERT_GT(settings.calibration_length_mm, 0) << "the shipped config offers a calibration";
  view_ = std::make_unique<control::ServoDisplay>(kTitle, settings);
  showFor(300ms);
  ASSERT_TRUE(windowOrigin(xvfb_->name(), &ox_, &oy_));
  std::optional<control::CalibratedSpacing> calibration;
  auto collect = [&] {
    const control::DisplayEvents ev = view_->show(frame_, *loop_, &loop_->servo().route());
    if (ev.target) target_ = ev.target;
    if (ev.calibration) calibration = ev.calibration;
    return calibration.has_value();
  };
  ASSERT_EQ(run(xdo("mousemove " + at(160, 200) + " key c")), 0);
  showFor(1s);
  ASSERT_EQ(run(xdo("mousemove " + at(60, 40) + " click 1")), 0);
  showFor(1s);  // the first end gives no calibration yet, and sets no target
  {
    Screenshot shot(xvfb_->dpy());
    EXPECT_TRUE(shot.near(ox_ + 60 + 4, oy_ + 40, control::view_colour::kCalibration)) << "the first end's mark";
  }
  ASSERT_EQ(run(xdo("mousemove " + at(60 + 60, 40 + 80) + " click 1")), 0);  // 100 px away
  for (int i = 0; i < 250 && !collect(); ++i) std::this_thread::sleep_for(20ms);
  ASSERT_TRUE(calibration.has_value()) << "no calibration from the two clicks";
  EXPECT_NEAR(calibration->distance_px, 100.0, 1.5);
  EXPECT_NEAR(calibration->mm_per_px, settings.calibration_length_mm / 100.0, 0.015 * settings.calibration_length_mm / 100.0);
  EXPECT_FALSE(target_.has_value()) << "a calibration end is not a target";
  // The app hands the scale to the loop; the panel then says it is calibrated.
  loop_->setCalibratedPixelSpacing(calibration->mm_per_px);
  EXPECT_DOUBLE_EQ(loop_->pixelSpacingMm(), calibration->mm_per_px);
  // After the calibration a click sets the target again.
  ASSERT_EQ(run(xdo("mousemove " + at(200, 80) + " click 1")), 0);
  for (int i = 0; i < 250 && !target_; ++i) {
    collect();
    std::this_thread::sleep_for(20ms);
  }
  EXPECT_TRUE(target_.has_value()) << "clicks set targets once the calibration is done";
}
