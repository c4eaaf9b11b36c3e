valet_add_test(NAME sim_protocol_test LABEL unit
  SOURCES protocol_test.cc message_assembler_test.cc
  LIBS valet_sim_protocol)

valet_add_test(NAME sim_world_test LABEL unit
  SOURCES world_test.cc spawn_test.cc
  LIBS valet_sim_world valet_sim_spawn)
