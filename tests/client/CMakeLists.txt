# valet-car: unit tests of its pure parts, and integration tests with real
# valet-sim, valet-server and valet-car processes.
if(NOT TARGET valet_car)
  return()
endif()

valet_add_test(NAME client_unit_test LABEL unit
  SOURCES control_law_test.cc navigator_test.cc obstruction_watch_test.cc battery_test.cc
          corridor_test.cc
  LIBS valet_car_law_trial valet_car_navigator valet_car_watch valet_sim_world)

# FetchLot against in-process gRPC servers on loopback.
valet_add_test(NAME client_fetch_lot_test LABEL integration TIMEOUT 120
  SOURCES fetch_lot_test.cc
  LIBS valet_car_session valet_proto gRPC::grpc++)

# Integration: real processes. Needs the server and the simulator targets.
if(TARGET valet-server AND TARGET valet-sim AND TARGET valet_sim_test_support)
  valet_add_test(NAME client_car_process_test LABEL integration TIMEOUT 600
    SOURCES car_process_test.cc
    LIBS valet_process valet_sim_test_support valet_proto gRPC::grpc++)
  target_compile_definitions(client_car_process_test PRIVATE
    VALET_SIM_BINARY="$<TARGET_FILE:valet-sim>"
    VALET_SERVER_BIN="$<TARGET_FILE:valet-server>"
    VALET_CAR_BIN="$<TARGET_FILE:valet-car>")
  add_dependencies(client_car_process_test valet-server valet-sim valet-car)
endif()

# valet-car over mTLS (certificates made by the openssl CLI at test time).
if(TARGET valet_process AND TARGET valet_cert_test_support AND TARGET valet_transport)
  valet_add_test(NAME client_car_tls_test LABEL integration TIMEOUT 300
    SOURCES car_tls_test.cc
    LIBS valet_process valet_sim_test_support valet_cert_test_support valet_transport
         valet_proto gRPC::grpc++)
  target_compile_definitions(client_car_tls_test PRIVATE
    VALET_SIM_BINARY="$<TARGET_FILE:valet-sim>"
    VALET_SERVER_BIN="$<TARGET_FILE:valet-server>"
    VALET_CAR_BIN="$<TARGET_FILE:valet-car>")
  add_dependencies(client_car_tls_test valet-server valet-sim valet-car)
endif()
