# Hardware tests on real kernel interfaces, inside the qemu guest (scripts/vcan-guest.sh loads
# evdev, uinput and vcan): /dev/uinput devices play the master's sensor and foot switch for the
# real endoservo-master; the virtual CiA 401 I/O module and CiA 404 load-cell amplifier
# (endoservo-vinstruments) on vcan0 for the real endoservo-brake and endoservo-loadcell; and
# the whole terminal end to end. One GoogleTest binary per group, one guest boot per group.
pkg_check_modules(LIBEVDEV_TEST REQUIRED IMPORTED_TARGET libevdev)
add_library(hardware_test_support STATIC hardware_support.cpp ../realbus/child_process.cpp)
target_include_directories(hardware_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hardware_test_support PUBLIC endoservo::messaging endoservo::core PkgConfig::LIBEVDEV_TEST
  GTest::gtest PRIVATE endoservo::warnings)

set(hardware_exes
  ENDOSERVO_MASTER_EXE="$<TARGET_FILE:endoservo-master>"
  ENDOSERVO_BRAKE_EXE="$<TARGET_FILE:endoservo-brake>"
  ENDOSERVO_LOADCELL_EXE="$<TARGET_FILE:endoservo-loadcell>"
  ENDOSERVO_VINSTRUMENTS_EXE="$<TARGET_FILE:endoservo-vinstruments>"
  ENDOSERVO_VDRIVE_EXE="$<TARGET_FILE:endoservo-vdrive>"
  ENDOSERVO_SERVO_EXE="$<TARGET_FILE:endoservo-servo>")
foreach(group uinput loadcell brake terminal)
  add_executable(test_hardware_${group} test_hardware_${group}.cpp)
  target_link_libraries(test_hardware_${group} PRIVATE hardware_test_support endoservo::master endoservo::brake
    endoservo::loadcell endoservo::canopen endoservo::can GTest::gtest_main endoservo::warnings)
  target_compile_definitions(test_hardware_${group} PRIVATE ${hardware_exes})
  add_dependencies(test_hardware_${group} endoservo-master endoservo-brake endoservo-loadcell
    endoservo-vinstruments endoservo-vdrive endoservo-servo)
endforeach()
endoservo_add_vcan_test(NAME hardware_uinput_master COMMAND $<TARGET_FILE:test_hardware_uinput>
  TIMEOUT 150 LABELS hardware)
endoservo_add_vcan_test(NAME hardware_loadcell COMMAND $<TARGET_FILE:test_hardware_loadcell>
  TIMEOUT 120 LABELS hardware)
endoservo_add_vcan_test(NAME hardware_brake COMMAND $<TARGET_FILE:test_hardware_brake>
  TIMEOUT 120 LABELS hardware)
# The whole terminal: uinput -> endoservo-master -> LCM -> endoservo-servo -> CAN -> virtual
# drives, with the load cell and the brake: named for each group it exercises. Seven processes
# on the guest's one emulated CPU: on a loaded host (load 10+ on 2 cores) the servo loop runs
# at ~5 Hz in the guest, arms and moves the drives the right way but under-samples the
# master's velocity, so the scale check fails. Opt in where the host has room:
#   cmake -DENDOSERVO_HARDWARE_E2E=ON build && ctest -R hardware_e2e
option(ENDOSERVO_HARDWARE_E2E "Register the whole-terminal test in the qemu guest (needs an idle host)" OFF)
if(ENDOSERVO_HARDWARE_E2E)
  endoservo_add_vcan_test(NAME hardware_e2e_uinput_loadcell_brake COMMAND $<TARGET_FILE:test_hardware_terminal>
    TIMEOUT 400 LABELS hardware)
endif()
