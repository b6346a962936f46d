# The live view (endoservo-servo --display) in a real X server: the test starts its own Xvfb,
# drives the window with xdotool (drag, click, key) and reads the screen back (XGetImage).
# Needs xvfb and xdotool (scripts/install-deps.sh); fails saying so when they are missing.
find_package(X11 REQUIRED)
add_executable(test_display_xvfb test_display_xvfb.cpp)
target_link_libraries(test_display_xvfb PRIVATE endoservo_servo_display endoservo::control X11::X11
  GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_display_xvfb TEST_PREFIX "xvfb." PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
