# Fuzz targets (libFuzzer entry points, one file each) and their corpora in corpus/<target>/:
# the seeds, plus every input that ever crashed a target, kept as a regression input.
#   - ENDOSERVO_FUZZ=ON (clang, scripts/fuzz.sh): fuzz_<target>, the libFuzzer executables.
#   - otherwise (the normal gcc build): fuzz_replay_<target> runs the target's entry function
#     over its corpus, registered as the ctest fuzz_replay_<target> (label fuzz), so CI
#     exercises every target and every kept crash without clang.
set(ENDOSERVO_FUZZ_CORPUS "${CMAKE_CURRENT_SOURCE_DIR}/corpus")

function(endoservo_add_fuzz_target name)
  if(ENDOSERVO_FUZZ)
    set(exe fuzz_${name})
    add_executable(${exe} fuzz_${name}.cpp)
    target_link_options(${exe} PRIVATE -fsanitize=fuzzer)
  else()
    set(exe fuzz_replay_${name})
    add_executable(${exe} fuzz_${name}.cpp replay_main.cpp)
    add_test(NAME fuzz_replay_${name} COMMAND ${exe} "${ENDOSERVO_FUZZ_CORPUS}/${name}")
    set_tests_properties(fuzz_replay_${name} PROPERTIES LABELS fuzz TIMEOUT 120)
  endif()
  target_include_directories(${exe} PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}")
  target_link_libraries(${exe} PRIVATE ${ARGN} endoservo::can endoservo::warnings)  # can: fuzz_input.hpp
endfunction()

endoservo_add_fuzz_target(lcm_messages endoservo::messaging endoservo::lcm_convert)
endoservo_add_fuzz_target(frame_codec endoservo::messaging)
endoservo_add_fuzz_target(can_frames endoservo::can)
endoservo_add_fuzz_target(canopen_master endoservo::canopen endoservo::can)
endoservo_add_fuzz_target(canopen_drive endoservo::vdrive endoservo::canopen endoservo::can)
endoservo_add_fuzz_target(config endoservo::supervisor endoservo::tracking endoservo::axes endoservo::messaging)
endoservo_add_fuzz_target(box_files endoservo::evaluation)
endoservo_add_fuzz_target(sequence endoservo::evaluation)
endoservo_add_fuzz_target(dicom endoservo::dicom)

# A program that writes the seed corpus (valid messages of every type, frames, CAN traffic of
# a bring-up, the shipped config files with overrides, box files, a small sequence).
add_executable(fuzz_make_seeds make_seeds.cpp)
target_include_directories(fuzz_make_seeds PRIVATE "${CMAKE_SOURCE_DIR}/tests/messaging")
target_link_libraries(fuzz_make_seeds PRIVATE endoservo::messaging endoservo_dicom_test_files endoservo::warnings)
if(ENDOSERVO_FUZZ)
  target_link_options(fuzz_make_seeds PRIVATE -fsanitize=fuzzer-no-link)
endif()
