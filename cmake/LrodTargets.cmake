# Helpers that give every lrod target the same flags.

# Warnings as errors on our own code only, except in Release builds.
# GCC 12 reports false -Warray-bounds / -Wstringop-overflow inside Eigen's SSE code for
# fixed-size vectors; those two are off. At -O3 (the `release` preset) it also reports false
# positives from code inlined out of Eigen and std::string (-Waggressive-loop-optimizations,
# -Wrestrict), so there warnings stay warnings; the `dev` build, which CI runs, keeps -Werror.
function(lrod_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra $<$<NOT:$<CONFIG:Release>>:-Werror>
    -Wno-array-bounds -Wno-stringop-overflow)
endfunction()

# lrod_library(NAME SOURCES a.cc b.cc DEPS x y)
# A static library with the repository root on its include path (includes read "discovery/x.h").
function(lrod_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_library(${name} STATIC ${ARG_SOURCES})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  target_link_libraries(${name} PUBLIC ${ARG_DEPS})
  lrod_warnings(${name})
endfunction()

# lrod_executable(NAME SOURCES a.cc DEPS x y)
function(lrod_executable name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS})
  lrod_warnings(${name})
endfunction()

# lrod_test(NAME SOURCES a_test.cc LABEL unit|integration|slow DEPS x y)
# One gtest binary; every TEST in it is registered with CTest under LABEL.
function(lrod_test name)
  if(NOT LROD_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(ARG "" "LABEL;TIMEOUT" "SOURCES;DEPS" ${ARGN})
  if(NOT ARG_LABEL)
    set(ARG_LABEL unit)
  endif()
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 120)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gmock GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    LROD_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LROD_BINARY_DIR="${PROJECT_BINARY_DIR}")
  lrod_warnings(${name})
  gtest_discover_tests(${name}
    PROPERTIES LABELS ${ARG_LABEL} TIMEOUT ${ARG_TIMEOUT}
    DISCOVERY_TIMEOUT 60)
endfunction()
