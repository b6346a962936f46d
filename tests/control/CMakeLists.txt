# The control loop without a robot: each stage of a period (input snapshot, track, servo,
# supervisor, axes, publish) and ControlLoop::step against mock axes, sink and wall clock.
add_executable(test_control test_loop_stages.cpp test_control_loop.cpp test_length_calibration.cpp)
target_link_libraries(test_control PRIVATE endoservo::control GTest::gmock GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_control PROPERTIES LABELS control)
