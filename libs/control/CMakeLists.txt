# control: the control terminal's loop, tracker -> visual servo -> safety supervisor -> slave
# axes, with LCM in and out (ControlLoop); the terminal that runs it with each job on its own
# thread (Terminal: control, LCM in, roadmap worker, output publisher, live view, and the
# lock-free hand-offs between them); the periodic runner; the LCM output sink and the replay
# axes. This is what runs on the terminal: it uses only what the terminal sees (frames, master,
# force, axes) and never links the simulated world (libs/sim, libs/vdrive, libs/harness); the
# check below fails the configure step if it ever does.
add_library(endoservo_control
  src/control_loop.cpp
  src/handoff.cpp
  src/length_calibration.cpp
  src/live_view.cpp
  src/loop_stages.cpp
  src/motion_worker.cpp
  src/output_publisher.cpp
  src/periodic_runner.cpp
  src/realtime_loop.cpp
  src/roadmap_worker.cpp
  src/terminal.cpp)
add_library(endoservo::control ALIAS endoservo_control)
target_include_directories(endoservo_control PUBLIC include)
target_link_libraries(endoservo_control
  PUBLIC endoservo::servo endoservo::supervisor endoservo::tracking endoservo::axes endoservo::lcm_convert endoservo::roadmap
         endoservo::can endoservo::messaging endoservo::lcm_types endoservo::opencv endoservo::core
  PRIVATE endoservo::warnings Threads::Threads)

# The layout rule, checked on the link closure once every target is defined (deferred to the
# end of the top-level directory): the terminal's loop must not reach the simulated world
# through any dependency, direct or transitive.
set(ENDOSERVO_SIMULATED_WORLD_TARGETS endoservo_sim endoservo_vdrive endoservo_harness
    CACHE INTERNAL "libraries of the simulated world, which the terminal must not link")
function(endoservo_link_closure target out_var)
  set(seen "")
  set(todo "${target}")
  while(todo)
    list(POP_FRONT todo t)
    if(NOT TARGET "${t}")
      continue()
    endif()
    get_target_property(aliased "${t}" ALIASED_TARGET)
    if(aliased)
      set(t "${aliased}")
    endif()
    if("${t}" IN_LIST seen)
      continue()
    endif()
    list(APPEND seen "${t}")
    get_target_property(type "${t}" TYPE)
    set(deps "")
    get_target_property(iface "${t}" INTERFACE_LINK_LIBRARIES)
    if(iface)
      list(APPEND deps ${iface})
    endif()
    if(NOT type STREQUAL "INTERFACE_LIBRARY")
      get_target_property(direct "${t}" LINK_LIBRARIES)
      if(direct)
        list(APPEND deps ${direct})
      endif()
    endif()
    foreach(d IN LISTS deps)
      # $<LINK_ONLY:x> and similar wrappers around a target name.
      string(REGEX REPLACE "^\\$<LINK_ONLY:(.*)>$" "\\1" d "${d}")
      list(APPEND todo "${d}")
    endforeach()
  endwhile()
  set(${out_var} "${seen}" PARENT_SCOPE)
endfunction()
function(endoservo_check_terminal_layout)
  endoservo_link_closure(endoservo_control closure)
  foreach(forbidden IN LISTS ENDOSERVO_SIMULATED_WORLD_TARGETS)
    if(forbidden IN_LIST closure)
      message(FATAL_ERROR "layout: endoservo_control (libs/control, what runs on the terminal) "
                          "links ${forbidden}, a library of the simulated world. Link closure: "
                          "${closure}. Move what needs it to libs/harness.")
    endif()
  endforeach()
  message(STATUS "layout: libs/control links none of ${ENDOSERVO_SIMULATED_WORLD_TARGETS}")
endfunction()
cmake_language(DEFER DIRECTORY "${CMAKE_SOURCE_DIR}" CALL endoservo_check_terminal_layout)
