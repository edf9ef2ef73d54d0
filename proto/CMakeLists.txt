# proto/lrod.proto compiled once (messages + gRPC stubs) into lrod_proto, which every process
# links. Generated files land in the build tree under proto/.
set(LROD_PROTO_SRC ${CMAKE_CURRENT_SOURCE_DIR}/lrod.proto)
set(LROD_PROTO_OUT ${PROJECT_BINARY_DIR}/proto)
set(LROD_PROTO_GENERATED
  ${LROD_PROTO_OUT}/lrod.pb.cc ${LROD_PROTO_OUT}/lrod.pb.h
  ${LROD_PROTO_OUT}/lrod.grpc.pb.cc ${LROD_PROTO_OUT}/lrod.grpc.pb.h)
add_custom_command(
  OUTPUT ${LROD_PROTO_GENERATED}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${LROD_PROTO_OUT}
  COMMAND protobuf::protoc
    --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
    --cpp_out=${LROD_PROTO_OUT}
    --grpc_out=${LROD_PROTO_OUT}
    --plugin=protoc-gen-grpc=${GRPC_CPP_PLUGIN}
    ${LROD_PROTO_SRC}
  DEPENDS ${LROD_PROTO_SRC}
  COMMENT "protoc lrod.proto"
  VERBATIM)
# Generated code is not ours: no -Werror on it.
add_library(lrod_proto STATIC ${LROD_PROTO_OUT}/lrod.pb.cc ${LROD_PROTO_OUT}/lrod.grpc.pb.cc)
target_include_directories(lrod_proto PUBLIC ${PROJECT_BINARY_DIR})
target_link_libraries(lrod_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)

# gRPC conventions shared by every process (status conversion, message limits, channels).
lrod_library(lrod_grpc_util SOURCES grpc_util.cc DEPS lrod_proto gRPC::grpc++ absl::status)

# What a v1::ObjectFilter means (validation and matching), shared by the coordinator and the
# client's --data-dir mode.
lrod_library(lrod_object_filter SOURCES object_filter.cc DEPS lrod_proto absl::status absl::strings)
lrod_test(object_filter_test SOURCES object_filter_test.cc LABEL unit DEPS lrod_object_filter)
