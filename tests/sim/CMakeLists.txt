# Tests of the simulator library: phantom loading and its errors, wire kinematics, force model,
# renderer, scripted master commands, and the ASMS tracker following a rendered tip.
add_executable(test_sim
  sim_test_support.cpp
  test_phantom.cpp
  test_wire.cpp
  test_force_model.cpp
  test_renderer.cpp
  test_master_script.cpp
  test_tracking_on_sim.cpp
  test_anatomy.cpp)
target_link_libraries(test_sim PRIVATE endoservo::sim endoservo::tracking GTest::gtest_main
                      endoservo::warnings)
gtest_discover_tests(test_sim DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# The app end to end (runs endoservo-sim for a few seconds, reads back its LCM log).
add_executable(test_sim_app test_sim_app.cpp)
target_link_libraries(test_sim_app PRIVATE endoservo::messaging endoservo::core GTest::gtest_main
                      endoservo::warnings)
target_compile_definitions(test_sim_app PRIVATE ENDOSERVO_SIM_APP="$<TARGET_FILE:endoservo-sim>")
add_dependencies(test_sim_app endoservo-sim)
gtest_discover_tests(test_sim_app DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# Render and physics-step times (Google Benchmark; not a ctest test).
add_executable(bench_sim bench_sim.cpp)
target_link_libraries(bench_sim PRIVATE endoservo::sim benchmark::benchmark endoservo::warnings)

# endoservo-sim's virtual drives on vcan0 inside the qemu guest, commanded by the real master.
add_executable(test_sim_vcan test_sim_vcan.cpp)
target_link_libraries(test_sim_vcan PRIVATE endoservo::axes endoservo::can endoservo::messaging
                      endoservo::core GTest::gtest_main endoservo::warnings)
target_compile_definitions(test_sim_vcan PRIVATE ENDOSERVO_SIM_APP="$<TARGET_FILE:endoservo-sim>"
  ENDOSERVO_TEST_WAIT_SCALE=${ENDOSERVO_TEST_WAIT_SCALE})
add_dependencies(test_sim_vcan endoservo-sim)
endoservo_add_vcan_test(NAME sim_vcan COMMAND $<TARGET_FILE:test_sim_vcan> TIMEOUT 120)
