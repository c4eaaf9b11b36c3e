# The world (pure physics, unit-tested without sockets), spawning, the
# network server, and the valet-sim binary.
add_library(valet_sim_world STATIC world.cc ray_cast.cc)
target_link_libraries(valet_sim_world PUBLIC valet_sim_protocol)
valet_target_defaults(valet_sim_world)

add_library(valet_sim_spawn STATIC spawn.cc)
target_link_libraries(valet_sim_spawn PUBLIC valet_lot valet_common)
valet_target_defaults(valet_sim_spawn)

add_library(valet_sim_server STATIC sim_server.cc reaction_log.cc)
target_link_libraries(valet_sim_server PUBLIC valet_sim_world valet_sim_protocol valet_sim_net)
valet_target_defaults(valet_sim_server)

add_executable(valet-sim main.cc)
target_link_libraries(valet-sim PRIVATE valet_sim_server valet_sim_spawn valet_lot CLI11::CLI11)
valet_target_defaults(valet-sim)
