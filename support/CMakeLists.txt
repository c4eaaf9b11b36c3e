# Helpers that tests and valet-bench both run on, outside tests/ so the
# dependency runs one way (tests and bench depend on support, never bench on
# tests). Nothing here links GoogleTest.

# The child-process runner (ChildProcess, RunProcess).
add_library(valet_process STATIC process.cc)
target_include_directories(valet_process PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_process PUBLIC Threads::Threads)
valet_target_defaults(valet_process)

# A dss client of valet-sim (SimClient).
add_library(valet_sim_client STATIC sim_client.cc)
target_include_directories(valet_sim_client PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_sim_client PUBLIC valet_sim_protocol valet_sim_net)
valet_target_defaults(valet_sim_client)

# Many synthetic cars on gRPC's callback API (DriveSwarm): load for the drain
# and thread tests, and the cars of `valet-bench swarm`.
if(TARGET valet_proto)
  add_library(valet_swarm STATIC swarm.cc)
  target_include_directories(valet_swarm PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(valet_swarm PUBLIC valet_proto gRPC::grpc++ Threads::Threads)
  valet_target_defaults(valet_swarm)
endif()
