# bench_axes: axes command -> frame latency and the gap between velocity commands at 1 kHz, on
# the in-process bus (`bench_axes`) or SocketCAN (`bench_axes --bus vcan0`). Not a ctest test on
# the host; one short run on vcan inside the qemu guest is registered, so the real-bus path is
# exercised in CI and its figures are printed in the test log.
add_executable(bench_axes bench_axes.cpp)
target_link_libraries(bench_axes PRIVATE endoservo::axes endoservo::vdrive CLI11::CLI11
                      endoservo::warnings)
endoservo_add_vcan_test(NAME bench_axes_vcan
                        COMMAND $<TARGET_FILE:bench_axes> --bus vcan0 --seconds 0.5
                        TIMEOUT 90)
