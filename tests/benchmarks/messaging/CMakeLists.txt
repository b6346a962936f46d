# Benchmarks of the messaging layer (run by hand, in a network namespace; see
# bench_transport.cpp). Only a 5-second smoke run is registered with ctest.
add_executable(bench_messaging_transport bench_transport.cpp)
target_link_libraries(bench_messaging_transport PRIVATE endoservo::messaging CLI11::CLI11
                      endoservo::warnings)

# Smoke run: 640x480 at 30 fps for 5 s over UDP multicast in a private namespace; fails if
# fewer than 90 % of the frames arrive or any is malformed (the figures are printed, not judged).
add_test(NAME messaging_bench_transport_smoke
  COMMAND "${CMAKE_SOURCE_DIR}/scripts/netns-run.sh" "$<TARGET_FILE:bench_messaging_transport>"
          --size 640x480 --fps 30 --duration-s 5 --min-received-fraction 0.9)
set_tests_properties(messaging_bench_transport_smoke PROPERTIES TIMEOUT 60)
