add_executable(valet-lotgen main.cc)
target_link_libraries(valet-lotgen PRIVATE valet_lot CLI11::CLI11)
valet_target_defaults(valet-lotgen)
