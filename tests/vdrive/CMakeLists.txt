# Unit tests of the virtual drive (stepped clock, scripted frames on the in-process bus) and
# of the CANopen master against it.
add_executable(test_vdrive
  test_motion.cpp
  test_state_machine.cpp
  test_virtual_drive.cpp
  test_virtual_node.cpp
  test_fault_schedule.cpp)
target_link_libraries(test_vdrive PRIVATE endoservo::vdrive GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_vdrive)

# The master (libs/axes CanopenSlaveAxes) against two virtual drives on the in-process bus.
add_executable(test_vdrive_master test_master_vs_drive.cpp)
target_link_libraries(test_vdrive_master PRIVATE
  endoservo::vdrive endoservo::axes GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_vdrive_master)
