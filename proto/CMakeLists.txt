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

# valet_grpc_std_protos: gRPC's own services from Debian's grpc-proto, as
# generated C++ for the server and the tests alike. The server needs their
# descriptors in the generated pool: reflection answers from that pool, and
# gRPC's default health service (not built from generated code) is resolvable
# only if health.pb.cc is linked. reflection/v1 is served by
# server/rpc/reflection_v1.cc; v1alpha is not here because libgrpc++_reflection
# carries its own generated copy (a second one would clash in the pool).
set(grpc_proto_dir /usr/share/grpc-proto)
if(NOT EXISTS "${grpc_proto_dir}/grpc/reflection/v1/reflection.proto")
  message(FATAL_ERROR "Debian package grpc-proto is missing (health and reflection v1 are "
                      "generated from it): apt-get install grpc-proto")
endif()
set(std_generated)
foreach(name grpc/health/v1/health grpc/reflection/v1/reflection)
  set(base "${proto_out}/${name}")
  list(APPEND std_generated "${base}.pb.cc" "${base}.pb.h" "${base}.grpc.pb.cc" "${base}.grpc.pb.h")
  add_custom_command(
    OUTPUT "${base}.pb.cc" "${base}.pb.h" "${base}.grpc.pb.cc" "${base}.grpc.pb.h"
    COMMAND protobuf::protoc
            --proto_path=${grpc_proto_dir}
            --cpp_out=${proto_out}
            --grpc_out=${proto_out}
            --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
            "${grpc_proto_dir}/${name}.proto"
    DEPENDS "${grpc_proto_dir}/${name}.proto" protobuf::protoc gRPC::grpc_cpp_plugin
    COMMENT "protoc ${name}.proto")
endforeach()
add_library(valet_grpc_std_protos STATIC ${std_generated})
target_include_directories(valet_grpc_std_protos PUBLIC "${proto_out}")
target_link_libraries(valet_grpc_std_protos PUBLIC protobuf::libprotobuf gRPC::grpc++)
