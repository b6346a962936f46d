# endoservo-servo: the control terminal's servo process (libs/control: tracker -> servo ->
# supervisor -> axes, LCM in and out), and with --sim the closed loop against the in-process
# simulator (main job). Only option parsing, config, signals and the live display live here;
# the display is a small library of its own so that tests/display drives it in a real X server.
find_package(X11 REQUIRED)
add_library(endoservo_servo_display STATIC servo_display.cpp)
target_include_directories(endoservo_servo_display PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(endoservo_servo_display PUBLIC endoservo::control endoservo::visp X11::X11
  PRIVATE endoservo::warnings)
add_executable(endoservo-servo main.cpp)
target_link_libraries(endoservo-servo PRIVATE
  endoservo_servo_display endoservo::control endoservo::harness CLI11::CLI11 spdlog::spdlog endoservo::warnings)
