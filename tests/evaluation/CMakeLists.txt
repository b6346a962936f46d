# Tests of the evaluation library (metrics, box files, sequences, plots, synthetic sequences).
add_executable(test_evaluation
  test_metrics.cpp
  test_box_io.cpp
  test_sequence.cpp
  test_synthetic.cpp
  test_plots.cpp)
target_link_libraries(test_evaluation PRIVATE endoservo::evaluation GTest::gtest_main
                      endoservo::warnings)
gtest_discover_tests(test_evaluation DISCOVERY_TIMEOUT 60)
