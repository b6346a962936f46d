# Benchmark of the tracker (tracking only): ASMS against OpenCV's KCF and CSRT on the same
# generated frames. Built, not registered as a test (timings are not assertions).
add_executable(bench_tracking bench_tracking.cpp)
target_link_libraries(bench_tracking PRIVATE endoservo::evaluation endoservo::tracking
                      endoservo::core benchmark::benchmark endoservo::warnings)
# A tiny smoke run (ASMS grey 640x480 only, a few iterations) so CI notices a benchmark that no
# longer starts; it asserts nothing about time.
add_test(NAME bench_tracking_smoke
  COMMAND bench_tracking --benchmark_filter=asms/grey/640x480 --benchmark_min_time=0.01
          --benchmark_repetitions=1)
set_tests_properties(bench_tracking_smoke PROPERTIES TIMEOUT 120)

# The ablation over every world: prints tables, asserts nothing.
add_executable(bench_tracking_ablation bench_tracking_ablation.cpp)
target_link_libraries(bench_tracking_ablation PRIVATE endoservo_tracking_worlds endoservo::warnings)
target_compile_definitions(bench_tracking_ablation PRIVATE
  ENDOSERVO_DATA_DIR="${ENDOSERVO_DATA_DIR}")
