# The terminal's threads: the hand-offs between them, the periodic runner, the output
# publisher, the roadmap worker, the live view's e-stop, and a roadmap that arrives while the
# loop runs (in auto, on the simulated world in simulated time).
add_executable(test_terminal
  ${CMAKE_SOURCE_DIR}/tests/sim/sim_test_support.cpp
  test_handoff.cpp
  test_terminal.cpp
  test_roadmap_in_auto.cpp)
target_include_directories(test_terminal PRIVATE ${CMAKE_SOURCE_DIR}/tests/sim)
target_link_libraries(test_terminal PRIVATE endoservo::control endoservo::harness GTest::gmock GTest::gtest_main
  endoservo::warnings)
gtest_discover_tests(test_terminal DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120 LABELS control)
