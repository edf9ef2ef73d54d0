# The worker: leases tasks, runs candidates and the local step, commits partial models.
lrod_library(lrod_worker
  SOURCES worker.cc
  DEPS lrod_common lrod_wire lrod_grpc_util lrod_pipeline lrod_results lrod_proto gRPC::grpc++ spdlog::spdlog)
lrod_executable(lrod-worker SOURCES main.cc DEPS lrod_worker CLI11::CLI11 spdlog::spdlog)
