# Tests of the LCM types and the messaging layer (deterministic: memq:// and file://), of the
# tracker service, and the integration tests over real UDP multicast in a network namespace of
# their own (scripts/netns-run.sh).
add_executable(test_messaging_types test_lcm_types.cpp test_wire_check.cpp)
target_link_libraries(test_messaging_types PRIVATE endoservo::messaging GTest::gtest_main
                      endoservo::warnings)
gtest_discover_tests(test_messaging_types DISCOVERY_TIMEOUT 60)

add_executable(test_messaging test_bus.cpp test_frame_codec.cpp test_messaging_config.cpp)
target_link_libraries(test_messaging PRIVATE endoservo::messaging GTest::gtest_main
                      endoservo::warnings)
gtest_discover_tests(test_messaging DISCOVERY_TIMEOUT 60)

add_executable(test_messaging_trackd test_trackd_service.cpp)
target_link_libraries(test_messaging_trackd PRIVATE endoservo_trackd_service endoservo::evaluation
                      GTest::gtest_main endoservo::warnings)
gtest_discover_tests(test_messaging_trackd DISCOVERY_TIMEOUT 60)

# Scripted master console and load cell for scripts/make-test-log.sh (not a test).
add_executable(messaging_session_signals tools/session_signals.cpp)
target_link_libraries(messaging_session_signals PRIVATE endoservo::messaging CLI11::CLI11
                      endoservo::warnings)

set(session_log "${CMAKE_SOURCE_DIR}/tests/data/session.lcmlog")
set(session_tracks "${CMAKE_SOURCE_DIR}/tests/data/session_tracks.lcmlog")

# lcm-logplayer -> endoservo-trackd -> lcm-logger over UDP multicast in a private namespace;
# the captured tip tracks must match the deterministic replay within 1 px.
add_test(NAME messaging_replay_over_udpm
  COMMAND "${CMAKE_SOURCE_DIR}/scripts/netns-run.sh"
          "${CMAKE_CURRENT_SOURCE_DIR}/replay_over_udpm.sh"
          "$<TARGET_FILE_DIR:endoservo-trackd>" "${session_log}")
set_tests_properties(messaging_replay_over_udpm PROPERTIES TIMEOUT 120)

# Regression: today's tracker on the recorded session gives the recorded tip tracks (within
# 1 px). A deliberate change of the tracker's behaviour: re-run scripts/make-test-log.sh.
add_test(NAME messaging_replay_regression
  COMMAND endoservo-replay-check --frames "${session_log}" --expected "${session_tracks}"
          --tolerance-px 1.0)
set_tests_properties(messaging_replay_regression PROPERTIES TIMEOUT 120)

# The same status for another reason fails the check: the first three tracks of the session,
# against the same with frame 1's text replaced (tip_tracks_three_another_reason.lcmlog).
add_test(NAME messaging_replay_fails_on_another_status_text
  COMMAND endoservo-replay-check --actual "${CMAKE_SOURCE_DIR}/tests/data/tip_tracks_three.lcmlog"
          --expected "${CMAKE_SOURCE_DIR}/tests/data/tip_tracks_three_another_reason.lcmlog")
set_tests_properties(messaging_replay_fails_on_another_status_text PROPERTIES TIMEOUT 60
  PASS_REGULAR_EXPRESSION
  "frame 1: status 0 says \"marker centred\", expected \"a marker-like blob refused: not on the wire from the last tip\".*status text on 1\\).*FAIL \\(tolerance")

# A log recorded before tip_track_t gained status_text (its first three tracks, from the earlier
# session_tracks.lcmlog) is refused as a whole, with the channel and both fingerprints named.
add_test(NAME messaging_replay_refuses_tracks_of_an_older_tip_track_t
  COMMAND endoservo-replay-check
          --actual "${CMAKE_SOURCE_DIR}/tests/data/tip_tracks_before_status_text.lcmlog"
          --expected "${CMAKE_SOURCE_DIR}/tests/data/tip_tracks_before_status_text.lcmlog")
set_tests_properties(messaging_replay_refuses_tracks_of_an_older_tip_track_t PROPERTIES TIMEOUT 60
  PASS_REGULAR_EXPRESSION
  "all 3 tip tracks on channel TIP_TRACK refused: tip_track_t: fingerprint 0x69dcccf4add7df29 is not this build's 0x[0-9a-f]+ \\(another type, or another version of it: a log recorded before the type changed\\)")


add_executable(test_messaging_camera test_camera_app.cpp)
target_link_libraries(test_messaging_camera PRIVATE endoservo::messaging endoservo_dicom_test_files
                      GTest::gtest_main endoservo::warnings)
target_compile_definitions(test_messaging_camera PRIVATE
  ENDOSERVO_CAMERA_APP="$<TARGET_FILE:endoservo-camera>")
add_dependencies(test_messaging_camera endoservo-camera)
gtest_discover_tests(test_messaging_camera DISCOVERY_TIMEOUT 60)
