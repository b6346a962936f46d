# lcm_types: the project's LCM message definitions (package endoservo_lcm, one struct per .lcm
# file). Debian's LCM 1.3.1 ships no CMake helpers, so lcm-gen runs here as a custom command
# into the build tree:
#   - C++ headers  -> INTERFACE target endoservo::lcm_types (include <endoservo_lcm/frame_t.hpp>)
#   - Java classes -> <build>/lcm_types/endoservo_lcm_types.jar, so that lcm-spy decodes the
#     project's channels:  CLASSPATH=<build>/lcm_types/endoservo_lcm_types.jar lcm-spy
find_program(ENDOSERVO_LCM_GEN lcm-gen REQUIRED)

file(GLOB ENDOSERVO_LCM_FILES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.lcm")
list(SORT ENDOSERVO_LCM_FILES)
set(ENDOSERVO_LCM_PACKAGE endoservo_lcm)

# --- C++ ---------------------------------------------------------------------------------
set(cpp_dir "${CMAKE_CURRENT_BINARY_DIR}/cpp")
set(cpp_headers "")
set(java_sources "")
set(java_dir "${CMAKE_CURRENT_BINARY_DIR}/java")
foreach(lcm_file IN LISTS ENDOSERVO_LCM_FILES)
  get_filename_component(type_name "${lcm_file}" NAME_WE)
  list(APPEND cpp_headers "${cpp_dir}/${ENDOSERVO_LCM_PACKAGE}/${type_name}.hpp")
  list(APPEND java_sources "${java_dir}/${ENDOSERVO_LCM_PACKAGE}/${type_name}.java")
endforeach()

add_custom_command(
  OUTPUT ${cpp_headers}
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${cpp_dir}"
  COMMAND "${ENDOSERVO_LCM_GEN}" --cpp --cpp-std c++11 --cpp-hpath "${cpp_dir}" ${ENDOSERVO_LCM_FILES}
  DEPENDS ${ENDOSERVO_LCM_FILES}
  COMMENT "lcm-gen --cpp: ${ENDOSERVO_LCM_PACKAGE} headers"
  VERBATIM)
add_custom_target(endoservo_lcm_types_cpp DEPENDS ${cpp_headers})

add_library(endoservo_lcm_types INTERFACE)
add_library(endoservo::lcm_types ALIAS endoservo_lcm_types)
# SYSTEM: the generated code is not ours to keep -Wall clean.
target_include_directories(endoservo_lcm_types SYSTEM INTERFACE "${cpp_dir}"
                           "${CMAKE_CURRENT_SOURCE_DIR}/include")
target_link_libraries(endoservo_lcm_types INTERFACE PkgConfig::LCM)
# Consumers are ordered after the generation (CMake >= 3.19 propagates INTERFACE dependencies).
add_dependencies(endoservo_lcm_types endoservo_lcm_types_cpp)

# --- Java, for lcm-spy ----------------------------------------------------------------------
option(ENDOSERVO_LCM_JAVA "Build the Java classes and jar of the LCM types (for lcm-spy)" ON)
if(ENDOSERVO_LCM_JAVA)
  find_package(Java 1.8 REQUIRED COMPONENTS Development)
  # liblcm-java installs the LCM runtime jar here; lcm-spy itself uses the same one.
  find_file(ENDOSERVO_LCM_RUNTIME_JAR lcm.jar PATHS /usr/share/java /usr/local/share/java
            NO_DEFAULT_PATH REQUIRED)
  set(classes_dir "${CMAKE_CURRENT_BINARY_DIR}/java-classes")
  set(ENDOSERVO_LCM_TYPES_JAR "${CMAKE_CURRENT_BINARY_DIR}/endoservo_lcm_types.jar"
      CACHE INTERNAL "Jar of the project's LCM types (CLASSPATH for lcm-spy)")
  add_custom_command(
    OUTPUT ${java_sources}
    COMMAND "${CMAKE_COMMAND}" -E make_directory "${java_dir}"
    COMMAND "${ENDOSERVO_LCM_GEN}" --java --jpath "${java_dir}" ${ENDOSERVO_LCM_FILES}
    DEPENDS ${ENDOSERVO_LCM_FILES}
    COMMENT "lcm-gen --java: ${ENDOSERVO_LCM_PACKAGE} classes"
    VERBATIM)
  add_custom_command(
    OUTPUT "${ENDOSERVO_LCM_TYPES_JAR}"
    COMMAND "${CMAKE_COMMAND}" -E rm -rf "${classes_dir}"
    COMMAND "${CMAKE_COMMAND}" -E make_directory "${classes_dir}"
    COMMAND "${Java_JAVAC_EXECUTABLE}" -nowarn -encoding UTF-8
            -cp "${ENDOSERVO_LCM_RUNTIME_JAR}" -d "${classes_dir}" ${java_sources}
    COMMAND "${Java_JAR_EXECUTABLE}" cf "${ENDOSERVO_LCM_TYPES_JAR}" -C "${classes_dir}" .
    DEPENDS ${java_sources}
    COMMENT "javac + jar: ${ENDOSERVO_LCM_TYPES_JAR}"
    VERBATIM)
  add_custom_target(endoservo_lcm_types_jar ALL DEPENDS "${ENDOSERVO_LCM_TYPES_JAR}")
endif()
