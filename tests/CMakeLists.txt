# End-to-end tests of the binaries (real processes, real files) and cross-module real-data tests.
if(NOT LROD_BUILD_TESTS)
  return()
endif()
lrod_test(cli_constraints_test SOURCES cli_constraints_test.cc LABEL integration DEPS nlohmann_json::nlohmann_json)
add_dependencies(cli_constraints_test lrod)
lrod_test(cli_eval_test SOURCES cli_eval_test.cc LABEL integration
  DEPS lrod_results opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)
add_dependencies(cli_eval_test lrod)

# Candidate generation on the real mOSD scenes (labelled PCDs): purity and object coverage.
lrod_test(candidates_mosd_test SOURCES candidates_mosd_test.cc LABEL integration
          DEPS lrod_discovery pcl_io pcl_common opencv_imgcodecs)

# `lrod run` on a short simulated stream: determinism across thread counts, objects, eval.
lrod_test(cli_run_test SOURCES cli_run_test.cc LABEL integration TIMEOUT 300
  DEPS nlohmann_json::nlohmann_json)
add_dependencies(cli_run_test lrod)

# The simulator's folder and its sim: URI read back through OpenDataset.
lrod_test(sim_folder_vs_uri_test SOURCES sim_folder_vs_uri_test.cc LABEL integration
  DEPS lrod_dataset lrod_sim)

# The service across processes: coordinator + workers on loopback = embedded run, with workers
# and the coordinator killed mid-job; stale leases; duplicate commits; object filters.
lrod_test(cluster_test SOURCES cluster_test.cc LABEL integration TIMEOUT 900
  DEPS lrod_grpc_util lrod_proto nlohmann_json::nlohmann_json)
add_dependencies(cluster_test lrod lrod-coordinator lrod-worker)

# The client commands: usage errors, --help, an unreachable coordinator, objects on a results
# folder, and ingest/submit/status/jobs/cancel/objects against a fake coordinator in the test.
lrod_test(cli_cluster_test SOURCES cli_cluster_test.cc LABEL integration
  DEPS lrod_proto lrod_grpc_util lrod_object_filter lrod_results nlohmann_json::nlohmann_json)
add_dependencies(cli_cluster_test lrod)

# `lrod run` through the service gives the objects of the in-memory pipeline.
lrod_test(service_vs_pipeline_test SOURCES service_vs_pipeline_test.cc LABEL integration TIMEOUT 300
  DEPS lrod_pipeline lrod_dataset lrod_sim nlohmann_json::nlohmann_json)
add_dependencies(service_vs_pipeline_test lrod)

# `lrod run` killed at each fault point, then resumed: the objects of an uninterrupted run.
if(LROD_FAULT_POINTS)
  lrod_test(fault_points_test SOURCES fault_points_test.cc LABEL integration TIMEOUT 300
    DEPS lrod_common lrod_coordinator nlohmann_json::nlohmann_json)
  add_dependencies(fault_points_test lrod)
endif()

# deploy/ (Dockerfile, compose, Kubernetes) against this build's binaries: commands, options,
# ports, volumes, and the Debian packages of the libraries they load. Debian's Python, with
# python3-yaml from scripts/setup.
add_test(NAME Deploy.ManifestsMatchTheBinaries
         COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/tests/deploy_check.py ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(Deploy.ManifestsMatchTheBinaries PROPERTIES LABELS integration TIMEOUT 60)
