cmake_minimum_required(VERSION 3.25)
project(lrod VERSION 0.1.0 LANGUAGES C CXX)

# lrod: Lifelong Robotic Object Discovery. See ../shared/DESIGN.md for the layout.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(LROD_BUILD_TESTS "Build the test suites" ON)
option(LROD_BUILD_BENCH "Build the benchmarks" ON)
# Fault points (common/fault_point.h) are for tests: builds with tests have them, but Release.
if(CMAKE_BUILD_TYPE STREQUAL "Release" OR NOT LROD_BUILD_TESTS)
  set(LROD_FAULT_POINTS_DEFAULT OFF)
else()
  set(LROD_FAULT_POINTS_DEFAULT ON)
endif()
option(LROD_FAULT_POINTS "Compile in the fault points that tests use to kill a process between two steps"
       ${LROD_FAULT_POINTS_DEFAULT})

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# Link only what a target uses: Debian's PCL targets drag VTK and OpenNI along.
add_link_options(-Wl,--as-needed)

list(APPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_SOURCE_DIR}/cmake")
include(LrodDependencies)
include(LrodTargets)

enable_testing()
if(LROD_BUILD_TESTS)
  include(GoogleTest)
endif()

# Every top-level folder with a CMakeLists.txt is part of the build, in dependency order.
# Adding a module: create the folder with its CMakeLists.txt and name it here.
set(LROD_MODULES common dataset proto discovery sim results eval pipeline storage coordinator worker client tests bench)
foreach(module IN LISTS LROD_MODULES)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt")
    add_subdirectory(${module})
  endif()
endforeach()
