# The multi-host deployment (label multihost): master console, terminal, image source and
# logger each in a network namespace on one bridge, LCM over udpm with ttl=1 across it, the
# drives on the terminal's own vcan0, netem on the master's link (scripts/multihost.sh). It
# needs veth, bridge, vcan and sch_netem: it runs in the vcan guest, one boot for every case, on
# two emulated CPUs with 1.5 GB (the servo locks ~350 MB, two simulators beside it).
add_executable(multihost_check multihost_check.cpp ../realbus/candump_log.cpp)
target_link_libraries(multihost_check PRIVATE endoservo::can endoservo::lcm_types PkgConfig::LCM endoservo::warnings)
add_dependencies(multihost_check endoservo-servo endoservo-sim endoservo-vdrive)
# The terminal's period in the guest (scripts/multihost.sh, servo_app.control_period_ms).
set(multihost_period_ms 20)
endoservo_add_vcan_test(NAME multihost_netem
  COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/run_multihost.sh" "${CMAKE_BINARY_DIR}/bin"
          "${CMAKE_CURRENT_BINARY_DIR}/lab" ${multihost_period_ms}
  TIMEOUT 300 CPUS 2 MEMORY_MB 1536 LABELS multihost)
