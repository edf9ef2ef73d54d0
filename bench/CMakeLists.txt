# Benchmarks, built with LROD_BUILD_BENCH (Google Benchmark or table-printing harnesses). Results
# and the commands that produced them are in BENCHMARKS.md.
if(NOT LROD_BUILD_BENCH)
  return()
endif()

lrod_executable(sim_bench SOURCES sim_bench.cc DEPS lrod_sim benchmark::benchmark)

# Candidate generation on real frames (mOSD PCDs, 7-Scenes PNG/JPEG): ms per 640x480 frame,
# per generator and step.
add_executable(candidates_bench candidates_bench.cc)
target_link_libraries(candidates_bench PRIVATE lrod_discovery pcl_io pcl_common opencv_imgcodecs
                      benchmark::benchmark)
target_compile_definitions(candidates_bench PRIVATE LROD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
lrod_warnings(candidates_bench)

# Candidates of a labelled dataset against its ground truth, one TSV row each (diagnostics of
# the candidate filters; see the file's header).
lrod_executable(candidate_diag SOURCES candidate_diag.cc DEPS lrod_dataset lrod_discovery opencv_imgcodecs)
# It also reads a dataset without labels (it divided by the labels' width, 0, and crashed).
# Passes when it exits 0 and prints at least one candidate row below the header.
add_test(NAME CandidateDiag.ReadsADatasetWithoutLabels
         COMMAND bash -c "set -o pipefail; \"$0\" \"$1\" | awk 'NR > 1 { n++ } END { exit n == 0 }'"
                 $<TARGET_FILE:candidate_diag>
                 "${PROJECT_SOURCE_DIR}/../shared/data/real/7scenes_redkitchen")
set_tests_properties(CandidateDiag.ReadsADatasetWithoutLabels PROPERTIES LABELS integration)
lrod_executable(global_diag SOURCES global_diag.cc DEPS lrod_pipeline lrod_dataset lrod_discovery)

# The object models' outlier removal: PCL's filter against StatisticalInliers' grid.
lrod_executable(outlier_bench SOURCES outlier_bench.cc DEPS lrod_discovery benchmark::benchmark)
