add_executable(valet-server main.cc options.cc check_lot.cc serve.cc)
target_link_libraries(valet-server PRIVATE valet_rpc valet_lot CLI11::CLI11 spdlog::spdlog)
valet_target_defaults(valet-server)
