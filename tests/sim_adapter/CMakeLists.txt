valet_add_test(NAME sim_protocol_test LABEL unit
  SOURCES protocol_test.cc message_assembler_test.cc
  LIBS valet_sim_protocol)

valet_add_test(NAME sim_world_test LABEL unit
  SOURCES world_test.cc spawn_test.cc
  LIBS valet_sim_world valet_sim_spawn)

# Integration tests run the real valet-sim binary on an ephemeral port.
add_library(valet_sim_test_support STATIC sim_process.cc)
target_include_directories(valet_sim_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_sim_test_support PUBLIC valet_process valet_sim_client)
target_compile_definitions(valet_sim_test_support PRIVATE
  VALET_SIM_BINARY="$<TARGET_FILE:valet-sim>")
valet_target_defaults(valet_sim_test_support)
add_dependencies(valet_sim_test_support valet-sim)

valet_add_test(NAME sim_conformance_test LABEL integration
  SOURCES sim_conformance_test.cc
  LIBS valet_sim_test_support)

valet_add_test(NAME dss_link_test LABEL integration
  SOURCES dss_link_test.cc
  LIBS valet_dss_link valet_sim_test_support)
