# Benchmark of the tracker (tracking only): ASMS against OpenCV's KCF and CSRT on the same
# generated frames. Built, not registered as a test (timings are not assertions).
add_executable(bench_tracking bench_tracking.cpp)
target_link_libraries(bench_tracking PRIVATE endoservo::evaluation endoservo::tracking
                      endoservo::core benchmark::benchmark endoservo::warnings)
