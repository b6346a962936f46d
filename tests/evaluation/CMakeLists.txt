# Tests of the evaluation library (metrics, box files, sequences, plots, synthetic sequences).
add_executable(test_evaluation
  test_metrics.cpp
  test_box_io.cpp
  test_sequence.cpp
  test_synthetic.cpp
  test_plots.cpp
  test_run.cpp)
target_link_libraries(test_evaluation PRIVATE endoservo::evaluation GTest::gtest_main
                      endoservo::warnings)
gtest_discover_tests(test_evaluation DISCOVERY_TIMEOUT 60)

# The offline tool end to end, through its exit status, stdout and stderr.
add_executable(test_evaluation_app test_track_app.cpp)
target_link_libraries(test_evaluation_app PRIVATE endoservo::evaluation endoservo_dicom_test_files
                      GTest::gtest_main endoservo::warnings)
target_compile_definitions(test_evaluation_app PRIVATE
  ENDOSERVO_TRACK_APP="$<TARGET_FILE:endoservo-track>")
add_dependencies(test_evaluation_app endoservo-track)
gtest_discover_tests(test_evaluation_app DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# Accuracy floors on the public sequences (ENDOSERVO_DATA_DIR); fails plainly when absent.
add_executable(test_evaluation_accuracy test_accuracy.cpp)
target_link_libraries(test_evaluation_accuracy PRIVATE endoservo::evaluation endoservo::core
                      GTest::gtest_main endoservo::warnings)
target_compile_definitions(test_evaluation_accuracy PRIVATE
  ENDOSERVO_DATA_DIR="${ENDOSERVO_DATA_DIR}")
gtest_discover_tests(test_evaluation_accuracy DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

