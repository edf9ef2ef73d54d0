lrod_library(lrod_common
  SOURCES exit_codes.cc memory.cc
  DEPS absl::status absl::statusor absl::strings spdlog::spdlog)
lrod_test(common_test SOURCES exit_codes_test.cc memory_test.cc thread_pool_test.cc LABEL unit DEPS lrod_common)
