# The coordinator: its logic (coordinator.cc), its store layout, the gRPC service, the binary.
lrod_library(lrod_coordinator
  SOURCES coordinator.cc records.cc store_layout.cc service.cc
  DEPS lrod_common lrod_storage lrod_wire lrod_grpc_util lrod_object_filter lrod_pipeline lrod_results
       lrod_proto gRPC::grpc++ spdlog::spdlog nlohmann_json::nlohmann_json)
lrod_executable(lrod-coordinator SOURCES main.cc DEPS lrod_coordinator CLI11::CLI11 spdlog::spdlog)
lrod_test(coordinator_test SOURCES coordinator_test.cc LABEL unit DEPS lrod_coordinator)
