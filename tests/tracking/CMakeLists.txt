# Unit and behaviour tests of the ASMS tracker (synthetic frames only; the accuracy floors on
# the public sequences are in tests/evaluation).
add_executable(test_tracking
  test_core.cpp
  test_tracker.cpp
  test_inputs.cpp)
target_link_libraries(test_tracking PRIVATE endoservo::tracking GTest::gtest_main
                      endoservo::warnings)
gtest_discover_tests(test_tracking PROPERTIES TIMEOUT 120)
