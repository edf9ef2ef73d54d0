# Every third-party dependency comes from Debian 12 (scripts/setup installs them).
find_package(absl CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs rgbd)
find_package(igraph CONFIG REQUIRED)
# PCL: only the components our .cc files use; the rest pulls VTK.
# VTK (pulled in by pcl_io's config) names MPI::MPI_C in its link interface.
find_package(MPI COMPONENTS C QUIET)
find_package(PCL 1.13 REQUIRED COMPONENTS common kdtree search features filters segmentation registration io)
find_package(Threads REQUIRED)

# Debian ships no CMake config for Protobuf: module mode.
find_package(Protobuf REQUIRED)
find_package(gRPC CONFIG REQUIRED)
find_program(GRPC_CPP_PLUGIN grpc_cpp_plugin REQUIRED)
find_package(RocksDB CONFIG REQUIRED)

if(LROD_BUILD_TESTS)
  find_package(GTest CONFIG REQUIRED)
endif()
if(LROD_BUILD_BENCH)
  find_package(benchmark CONFIG REQUIRED)
endif()

# The PCL components the algorithms use, as one target. Each component target carries its own
# include directories; PCL_INCLUDE_DIRS would drag VTK and Qt onto every compile line.
# Nothing links pcl_io: Debian's libpcl_io.so loads 67 shared libraries (VTK, OpenNI, boost) at
# process start; dataset/pcd_format.cc decodes PCD files itself.
# discovery/point_search.cc builds FLANN's k-d tree itself; FLANN's headers call LZ4 (its
# index serialization), so the LZ4 that libflann-dev depends on is linked too.
find_library(LROD_LZ4_LIBRARY NAMES lz4 REQUIRED)
if(NOT TARGET lrod_pcl)
  add_library(lrod_pcl INTERFACE)
  target_link_libraries(lrod_pcl INTERFACE
    pcl_common pcl_kdtree pcl_search pcl_features pcl_filters pcl_segmentation pcl_registration
    ${LROD_LZ4_LIBRARY})
endif()
