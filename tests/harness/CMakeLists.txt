# Tests of the harness (the simulated world): the simulated slave's virtual drives commanded by
# the real CANopen master, the simulated clock, the multi-rate scheduler, the advance's time per
# servo phase.
add_executable(test_harness
  ${CMAKE_SOURCE_DIR}/tests/sim/sim_test_support.cpp
  test_simulated_slave.cpp
  test_axis_state_follower.cpp
  test_phase_times.cpp)
target_include_directories(test_harness PRIVATE ${CMAKE_SOURCE_DIR}/tests/sim)
target_link_libraries(test_harness PRIVATE endoservo::harness GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_harness DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# The main job's plots (CSV beside the PNG; gnuplot draws it).
add_executable(test_run_plots test_run_plots.cpp)
target_link_libraries(test_run_plots PRIVATE endoservo::harness endoservo::evaluation endoservo::opencv
                      GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_run_plots)
