# endoservo-servo: the control terminal's servo process (tracker -> servo -> supervisor -> axes,
# LCM in and out), and with --sim the closed loop against the in-process simulator (main job).
# The loop itself is a small static library so that the end-to-end tests and the benchmark run
# exactly the app's code.
find_package(X11 REQUIRED)
set(_servo_app_needs endoservo::servo endoservo::supervisor endoservo::tracking endoservo::axes
    endoservo::sim endoservo::messaging endoservo::vdrive endoservo::can)
foreach(_t IN LISTS _servo_app_needs)
  if(NOT TARGET ${_t})
    message(WARNING "endoservo-servo: ${_t} is missing (not yet in the tree?); the servo app, "
                    "its end-to-end tests and its benchmark are not built")
    return()
  endif()
endforeach()
add_library(endoservo_servo_loop STATIC
  control_loop.cpp kinematic_axes.cpp closed_loop_run.cpp)
target_include_directories(endoservo_servo_loop PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(endoservo_servo_loop
  PUBLIC endoservo::servo endoservo::supervisor endoservo::tracking endoservo::axes endoservo::vdrive endoservo::can
         endoservo::sim endoservo::messaging endoservo::lcm_types endoservo::opencv endoservo::core
  PRIVATE endoservo::warnings)

add_executable(endoservo-servo main.cpp servo_display.cpp)
target_link_libraries(endoservo-servo PRIVATE
  endoservo_servo_loop endoservo::vdrive endoservo::can endoservo::visp X11::X11
  CLI11::CLI11 spdlog::spdlog endoservo::warnings)
