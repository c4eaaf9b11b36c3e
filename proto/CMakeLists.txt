# valet_proto: the generated C++ of proto/valet/v1/*.proto (messages and gRPC
# stubs). Generated code is not held to Valet's warning flags.
set(VALET_PROTO_FILES types fleet admin)
set(proto_out "${CMAKE_CURRENT_BINARY_DIR}")
set(generated)
foreach(name ${VALET_PROTO_FILES})
  set(src "${CMAKE_CURRENT_SOURCE_DIR}/valet/v1/${name}.proto")
  set(base "${proto_out}/valet/v1/${name}")
  list(APPEND generated "${base}.pb.cc" "${base}.pb.h" "${base}.grpc.pb.cc" "${base}.grpc.pb.h")
  add_custom_command(
    OUTPUT "${base}.pb.cc" "${base}.pb.h" "${base}.grpc.pb.cc" "${base}.grpc.pb.h"
    COMMAND protobuf::protoc
            --proto_path=${CMAKE_CURRENT_SOURCE_DIR}
            --cpp_out=${proto_out}
            --grpc_out=${proto_out}
            --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
            "${src}"
    DEPENDS "${src}" protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "protoc ${name}.proto")
endforeach()

add_library(valet_proto STATIC ${generated})
target_include_directories(valet_proto PUBLIC "${proto_out}")
target_link_libraries(valet_proto PUBLIC protobuf::libprotobuf gRPC::grpc++)
