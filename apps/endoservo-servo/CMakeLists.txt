# endoservo-servo: the control terminal's servo process (libs/control: tracker -> servo ->
# supervisor -> axes, LCM in and out), and with --sim the closed loop against the in-process
# simulator (main job). Only option parsing, config, signals and the live display live here.
find_package(X11 REQUIRED)
add_executable(endoservo-servo main.cpp servo_display.cpp)
target_link_libraries(endoservo-servo PRIVATE
  endoservo::control endoservo::harness endoservo::visp X11::X11 CLI11::CLI11 spdlog::spdlog endoservo::warnings)
