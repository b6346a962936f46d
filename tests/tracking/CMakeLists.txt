# Unit and behaviour tests of the ASMS tracker (synthetic frames only; the accuracy floors on
# the public sequences are in tests/evaluation).
add_executable(test_tracking
  test_core.cpp
  test_tracker.cpp
  test_inputs.cpp
  test_locators.cpp
  test_marker_split.cpp
  test_marker_wire_window.cpp
  test_search_after_loss.cpp)
target_link_libraries(test_tracking PRIVATE endoservo::tracking GTest::gtest_main
                      endoservo::warnings)
# The locators' status policies are tested on their private headers.
target_include_directories(test_tracking PRIVATE ${PROJECT_SOURCE_DIR}/libs/tracking/src)
gtest_discover_tests(test_tracking PROPERTIES TIMEOUT 120)

# The worlds the defaults are chosen on (shared/data and the simulator's variations), shared by
# the world tests below and the ablation benchmark (tests/benchmarks/tracking).
add_library(endoservo_tracking_worlds STATIC worlds/world_sequences.cpp worlds/hard_worlds.cpp)
target_include_directories(endoservo_tracking_worlds PUBLIC worlds)
target_link_libraries(endoservo_tracking_worlds
  PUBLIC endoservo::tracking endoservo::evaluation endoservo::sim endoservo::core endoservo::opencv
  PRIVATE endoservo::warnings)

# The defaults on every world (issue 8): floors on shared/data, the simulator's variations, a
# 1 px init shift, re-acquisition after a jump, the confidence flag.
add_executable(test_tracking_worlds test_worlds.cpp)
target_link_libraries(test_tracking_worlds PRIVATE endoservo_tracking_worlds GTest::gtest_main
                      endoservo::warnings)
target_compile_definitions(test_tracking_worlds PRIVATE ENDOSERVO_DATA_DIR="${ENDOSERVO_DATA_DIR}")
gtest_discover_tests(test_tracking_worlds PROPERTIES TIMEOUT 300)

# The worlds where X-ray is hard (issue 19): clips and crossing leads at three doses, jumps of
# 2-4 box sizes at 7.5 fps, the tip leaving the frame, a person-like plain target.
add_executable(test_tracking_hard_worlds test_hard_worlds.cpp)
target_link_libraries(test_tracking_hard_worlds PRIVATE endoservo_tracking_worlds GTest::gtest_main
                      endoservo::warnings)
gtest_discover_tests(test_tracking_hard_worlds PROPERTIES TIMEOUT 300 LABELS tracking)
