# valet-car: the car client. Small libraries with one job each, so tests can
# take the control law, the navigator, the obstruction watch and the battery
# without gRPC or sockets.
add_library(valet_car_control STATIC control_law.cc)
target_link_libraries(valet_car_control PUBLIC valet_common Eigen3::Eigen)
valet_target_defaults(valet_car_control)

add_library(valet_car_navigator STATIC navigator.cc corridor.cc)
target_link_libraries(valet_car_navigator PUBLIC valet_car_control)
valet_target_defaults(valet_car_navigator)

add_library(valet_car_watch STATIC obstruction_watch.cc battery.cc)
target_link_libraries(valet_car_watch PUBLIC valet_sim_protocol valet_common)
valet_target_defaults(valet_car_watch)

add_library(valet_car_session STATIC session.cc)
target_link_libraries(valet_car_session
  PUBLIC valet_proto valet_common Eigen3::Eigen gRPC::grpc++
  PRIVATE spdlog::spdlog)
valet_target_defaults(valet_car_session)

add_library(valet_car STATIC car.cc)
target_link_libraries(valet_car
  PUBLIC valet_car_session valet_car_navigator valet_car_watch
  PRIVATE spdlog::spdlog)
valet_target_defaults(valet_car)

add_executable(valet-car main.cc)
target_link_libraries(valet-car PRIVATE valet_car valet_dss_link valet_transport CLI11::CLI11
  spdlog::spdlog)
valet_target_defaults(valet-car)

# Control-law trials on the simulator's physics (tests, valet-car-lawbench).
add_library(valet_car_law_trial STATIC law_trial.cc)
target_link_libraries(valet_car_law_trial PUBLIC valet_car_navigator PRIVATE valet_sim_world)
valet_target_defaults(valet_car_law_trial)

add_executable(valet-car-lawbench lawbench_main.cc)
target_link_libraries(valet-car-lawbench PRIVATE valet_car_law_trial)
valet_target_defaults(valet-car-lawbench)
