if(LROD_FAULT_POINTS)
  set(LROD_FAULT_POINTS_VALUE 1)
else()
  set(LROD_FAULT_POINTS_VALUE 0)
endif()
configure_file(build_config.h.in ${PROJECT_BINARY_DIR}/common/build_config.h @ONLY)

lrod_library(lrod_common
  SOURCES exit_codes.cc fault_point.cc memory.cc
  DEPS absl::status absl::statusor absl::strings spdlog::spdlog)
lrod_test(common_test SOURCES exit_codes_test.cc fault_point_test.cc memory_test.cc thread_pool_test.cc
  LABEL unit DEPS lrod_common)
