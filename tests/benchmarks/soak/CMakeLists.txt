# bench_soak: the main job in real time with a random fault of the fault matrix every minute,
# in one process; prints the faults by kind, whether each ended in its expected state with its
# reason, and the RSS (scripts/soak.sh runs it; a benchmark, not a ctest test).
add_executable(bench_soak bench_soak.cpp)
target_link_libraries(bench_soak PRIVATE endoservo::harness endoservo::messaging endoservo::lcm_convert
  CLI11::CLI11 endoservo::warnings)
