# bench_soak: the main job in real time with a random fault of the fault matrix every minute,
# in one process; prints the faults by kind, whether each ended in its expected state with its
# reason, the RSS, and every period's lateness beside cyclictest's floor (scripts/soak.sh runs
# it; a benchmark, not a ctest test).
add_executable(bench_soak bench_soak.cpp)
# The machine's floor (cyclictest) beside the soak, as bench_terminal measures it.
target_include_directories(bench_soak PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../terminal)
target_link_libraries(bench_soak PRIVATE endoservo_bench_machine_floor endoservo::harness endoservo::messaging
  endoservo::lcm_convert CLI11::CLI11 endoservo::warnings)
