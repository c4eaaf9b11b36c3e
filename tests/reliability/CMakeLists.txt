# Fault tests against real processes (issue 9): crash storms.
if(NOT TARGET valet_rpc_test_support)
  return()
endif()
valet_add_test(NAME crash_storm_test LABEL integration TIMEOUT 900
  SOURCES crash_storm_test.cc
  LIBS valet_rpc_test_support valet_ledger valet_proto gRPC::grpc++)
target_include_directories(crash_storm_test PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(crash_storm_test valet-server)

# A real valet-car frozen with SIGSTOP past the heartbeat (issue 9): real
# valet-sim, valet-server and valet-car processes through the e2e harness.
if(TARGET valet_e2e_harness)
  valet_add_test(NAME car_sigstop_test LABEL integration TIMEOUT 300
    SOURCES car_sigstop_test.cc
    LIBS valet_e2e_harness valet_rpc_test_support)
endif()

# SIGTERM under a thousand Drive streams, at random moments (issue 21).
# VALET_DRAIN_SWARM_RUNS=20 (scripts/drain-storm) is the issue's full count.
# SERIAL: a thousand streams want the machine to themselves (the exit is timed).
valet_add_test(NAME drain_swarm_test LABEL integration TIMEOUT 900 SERIAL
  SOURCES drain_swarm_test.cc
  LIBS valet_rpc_test_support valet_swarm valet_ledger valet_proto gRPC::grpc++)
target_include_directories(drain_swarm_test PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(drain_swarm_test valet-server)

# Several valet-servers on one PostgreSQL database (issue 17): standby
# answers, the frozen active fenced, a database restart under load.
# SERIAL: it SIGKILLs and SIGSTOPs servers against take-over bounds, and its
# load made RaceTest and PresenceTest time out beside it in a full ctest -j2.
valet_add_test(NAME ha_test LABEL integration TIMEOUT 300 SERIAL
  SOURCES ha_test.cc
  LIBS valet_rpc_test_support valet_pg_cluster valet_process valet_ledger valet_proto
       valet_grpc_std_protos valet_transport gRPC::grpc++)
target_include_directories(ha_test PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(ha_test valet-server)
