# The `lrod` command-line client. Each command family lives in its own cmd_*.cc.

# What the client commands need to talk to a coordinator, as libraries that tests (and the
# embedded `lrod run`) link: the connection policy and the objects' shared form (core), and
# ingest, which compresses frames with proto/convert.cc (lrod_convert).
lrod_library(lrod_client_core
  SOURCES coordinator_client.cc object_query.cc
  DEPS lrod_proto lrod_grpc_util lrod_object_filter lrod_results gRPC::grpc++
       nlohmann_json::nlohmann_json absl::status absl::statusor absl::strings absl::str_format)
lrod_library(lrod_client_lib
  SOURCES ingest_client.cc
  DEPS lrod_client_core lrod_wire lrod_dataset lrod_discovery lrod_common)

lrod_executable(lrod
  SOURCES main.cc cmd_common.cc cmd_cluster.cc cmd_constraints.cc cmd_eval.cc cmd_objects.cc
          cmd_run.cc cmd_sim.cc render_model.cc
  DEPS lrod_client_lib lrod_common lrod_discovery lrod_dataset lrod_results lrod_eval
       lrod_pipeline lrod_sim lrod_object_filter lrod_coordinator lrod_worker
       CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json absl::time opencv_imgcodecs opencv_imgproc)
target_include_directories(lrod PRIVATE ${PROJECT_SOURCE_DIR})
target_compile_definitions(lrod PRIVATE LROD_VERSION="${PROJECT_VERSION}")

# Unit tests of the client library; ingest against an in-process fake coordinator.
lrod_test(client_object_query_test SOURCES object_query_test.cc coordinator_client_test.cc
  LABEL unit DEPS lrod_client_core)
lrod_test(client_ingest_test SOURCES ingest_client_test.cc LABEL unit
  DEPS lrod_client_lib lrod_dataset lrod_sim)
lrod_test(client_render_test SOURCES render_model_test.cc render_model.cc LABEL unit
  DEPS lrod_results opencv_core opencv_imgproc opencv_imgcodecs)
