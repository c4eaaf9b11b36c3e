add_executable(valet-server main.cc options.cc check_lot.cc)
target_link_libraries(valet-server PRIVATE valet_lot CLI11::CLI11)
valet_target_defaults(valet-server)
