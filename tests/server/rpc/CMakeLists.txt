# Integration tests: a real valet-server process on an ephemeral port with a
# temp database, driven by gRPC clients. Health and reflection v1 clients come
# from valet_grpc_std_protos (proto/CMakeLists.txt), the copy the server
# links; the v1alpha reflection client is generated here from Debian's
# grpc-proto, for the tests only (the server's v1alpha is libgrpc++_reflection's).
if(NOT TARGET valet-server OR NOT TARGET valet_proto)
  return()
endif()

set(grpc_proto_dir /usr/share/grpc-proto)
set(rpc_tests fleet_test admin_test race_test lifecycle_test manager_test bad_input_test
  presence_test drain_test durable_manager_test reconnect_storm_test resync_test
  pipelined_rpc_test pickup_reaction_test)
set(v1alpha grpc/reflection/v1alpha/reflection)
set(v1alpha_base "${CMAKE_CURRENT_BINARY_DIR}/${v1alpha}")
add_custom_command(
  OUTPUT "${v1alpha_base}.pb.cc" "${v1alpha_base}.pb.h" "${v1alpha_base}.grpc.pb.cc"
         "${v1alpha_base}.grpc.pb.h"
  COMMAND protobuf::protoc --proto_path=${grpc_proto_dir}
          --cpp_out=${CMAKE_CURRENT_BINARY_DIR} --grpc_out=${CMAKE_CURRENT_BINARY_DIR}
          --plugin=protoc-gen-grpc=$<TARGET_FILE:gRPC::grpc_cpp_plugin>
          "${grpc_proto_dir}/${v1alpha}.proto"
  DEPENDS "${grpc_proto_dir}/${v1alpha}.proto"
  COMMENT "protoc ${v1alpha}.proto (client for the tests)")
add_library(valet_reflection_v1alpha_client STATIC
  "${v1alpha_base}.pb.cc" "${v1alpha_base}.grpc.pb.cc")
target_include_directories(valet_reflection_v1alpha_client PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(valet_reflection_v1alpha_client PUBLIC protobuf::libprotobuf gRPC::grpc++)

add_library(valet_rpc_test_support STATIC server_process.cc car_client.cc)
target_include_directories(valet_rpc_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(valet_rpc_test_support PUBLIC
  VALET_SERVER_BIN="$<TARGET_FILE:valet-server>")
target_link_libraries(valet_rpc_test_support PUBLIC valet_proto valet_ledger valet_process valet_swarm gRPC::grpc++
  GTest::gtest)
valet_target_defaults(valet_rpc_test_support)

# Under ThreadSanitizer too: the calls that race each other in the server
# (streams, waiting reservations, reconnects, hand-overs). Not the drain
# and race tests: they assert time bounds or wait 30 s for a hand-over, and
# TSan's slowdown (45x for race_test's seed-16 run here) breaks those
# without any race.
set(rpc_tsan_tests fleet_test reconnect_storm_test pipelined_rpc_test)
foreach(t ${rpc_tests})
  set(tsan)
  if(t IN_LIST rpc_tsan_tests)
    set(tsan TSAN)
  endif()
  valet_add_test(NAME rpc_${t} LABEL integration TIMEOUT 300 ${tsan}
    SOURCES ${t}.cc
    LIBS valet_rpc_test_support)
  add_dependencies(rpc_${t} valet-server)
endforeach()
# 1,000 waiting ReservePath calls and the server's thread count (issue 15).
# SERIAL: a thousand streams and calls want the machine to themselves.
valet_add_test(NAME rpc_waiting_threads_test LABEL integration TIMEOUT 300 SERIAL
  SOURCES waiting_threads_test.cc
  LIBS valet_rpc_test_support valet_swarm valet_lot)
add_dependencies(rpc_waiting_threads_test valet-server)
target_link_libraries(rpc_lifecycle_test PRIVATE valet_grpc_std_protos
  valet_reflection_v1alpha_client)
target_link_libraries(rpc_bad_input_test PRIVATE valet_db_dump)

# Transport security: the access policy's pure parts (unit), and TLS, mTLS
# car identity and operator tokens against the real server with
# certificates made by the openssl CLI at test time (integration).
valet_add_test(NAME rpc_security_policy_test LABEL unit
  SOURCES security_policy_test.cc
  LIBS valet_rpc)
valet_add_test(NAME rpc_drive_outbox_test LABEL unit TSAN
  SOURCES drive_outbox_test.cc
  LIBS valet_rpc)
valet_add_test(NAME rpc_waiting_calls_test LABEL unit TSAN
  SOURCES waiting_calls_test.cc
  LIBS valet_rpc)
add_library(valet_cert_test_support STATIC ${PROJECT_SOURCE_DIR}/tests/support/test_certs.cc)
target_include_directories(valet_cert_test_support PUBLIC ${PROJECT_SOURCE_DIR})
valet_target_defaults(valet_cert_test_support)
if(TARGET valet_transport)
  valet_add_test(NAME rpc_security_test LABEL integration TIMEOUT 300
    SOURCES security_test.cc
    LIBS valet_rpc_test_support valet_cert_test_support valet_transport)
  add_dependencies(rpc_security_test valet-server)
  target_link_libraries(rpc_security_test PRIVATE valet_grpc_std_protos)  # health under mTLS
  valet_add_test(NAME rpc_security_startup_test LABEL integration TIMEOUT 300
    SOURCES security_startup_test.cc
    LIBS valet_cert_test_support valet_process)
  target_compile_definitions(rpc_security_startup_test PRIVATE
    VALET_SERVER_BIN="$<TARGET_FILE:valet-server>")
  add_dependencies(rpc_security_startup_test valet-server)
endif()
