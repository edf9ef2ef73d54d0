# The single-process discovery pipeline (`lrod run`) and its conversion to the results format.
lrod_library(lrod_pipeline
  SOURCES pipeline.cc run_results.cc
  DEPS lrod_discovery lrod_dataset lrod_results Threads::Threads)

lrod_test(pipeline_test SOURCES pipeline_test.cc LABEL unit DEPS lrod_pipeline)
