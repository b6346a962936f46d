# Hardware tests on real kernel interfaces, inside the qemu guest (scripts/vcan-guest.sh loads
# evdev, uinput and vcan): /dev/uinput devices play the master's sensor and foot switch for the
# real endoservo-master; the virtual CiA 401 I/O module and CiA 404 load-cell amplifier
# (endoservo-vinstruments) on vcan0 for the real endoservo-brake and endoservo-loadcell; and
# the whole terminal end to end. One GoogleTest binary per group, one guest boot per group.
pkg_check_modules(LIBEVDEV_TEST REQUIRED IMPORTED_TARGET libevdev)
add_library(hardware_test_support STATIC hardware_support.cpp ../realbus/child_process.cpp)
target_include_directories(hardware_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hardware_test_support PUBLIC endoservo::messaging endoservo::canopen endoservo::can endoservo::core PkgConfig::LIBEVDEV_TEST
  GTest::gtest PRIVATE endoservo::warnings)

set(hardware_exes
  ENDOSERVO_MASTER_EXE="$<TARGET_FILE:endoservo-master>"
  ENDOSERVO_BRAKE_EXE="$<TARGET_FILE:endoservo-brake>"
  ENDOSERVO_LOADCELL_EXE="$<TARGET_FILE:endoservo-loadcell>"
  ENDOSERVO_VINSTRUMENTS_EXE="$<TARGET_FILE:endoservo-vinstruments>"
  ENDOSERVO_VDRIVE_EXE="$<TARGET_FILE:endoservo-vdrive>"
  ENDOSERVO_SERVO_EXE="$<TARGET_FILE:endoservo-servo>"
  ENDOSERVO_TEST_WAIT_SCALE=${ENDOSERVO_TEST_WAIT_SCALE})
foreach(group uinput loadcell brake terminal)
  add_executable(test_hardware_${group} test_hardware_${group}.cpp)
  target_link_libraries(test_hardware_${group} PRIVATE hardware_test_support endoservo::master endoservo::brake endoservo::axes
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
# The whole terminal end to end: uinput -> endoservo-master -> LCM -> endoservo-servo -> CAN ->
# virtual drives, with the load cell and the brake; named for each group it exercises. Eight
# processes at the robot's scheduling (SCHED_FIFO) on two emulated CPUs; it checks order, sign,
# scale, state and reason, never the speed of the emulation. 60-150 s by the host's load. 1 GB: the
# servo locks its memory (mlockall) with ViSP and OpenCV mapped, ~350 MB.
endoservo_add_vcan_test(NAME hardware_e2e_uinput_loadcell_brake COMMAND $<TARGET_FILE:test_hardware_terminal>
  TIMEOUT 300 CPUS 2 MEMORY_MB 1024 LABELS hardware)
