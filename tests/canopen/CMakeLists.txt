# CANopen tests: pure (frames, SDO abort names, CiA 402 state machine) and the master against
# a scripted peer on the in-process bus (protocol corners).
add_executable(test_canopen test_codec.cpp test_cia402.cpp test_master_scripted.cpp test_sdo_client.cpp)
target_link_libraries(test_canopen PRIVATE endoservo::canopen GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_canopen TEST_PREFIX "canopen.")
