# The dss protocol codec (no networking), the POSIX socket helpers, the TCP
# link a car uses, and the headless simulator valet-sim.
add_library(valet_sim_protocol STATIC protocol.cc message_assembler.cc)
target_link_libraries(valet_sim_protocol PUBLIC valet_common)
valet_target_defaults(valet_sim_protocol)

add_library(valet_sim_net STATIC net.cc)
target_link_libraries(valet_sim_net PUBLIC valet_common)
valet_target_defaults(valet_sim_net)

add_library(valet_dss_link STATIC dss_link.cc)
target_link_libraries(valet_dss_link PUBLIC valet_sim_protocol valet_sim_net Threads::Threads)
valet_target_defaults(valet_dss_link)

add_subdirectory(sim)
