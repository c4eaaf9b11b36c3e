# valet-car: unit tests of its pure parts, and integration tests with real
# valet-sim, valet-server and valet-car processes.
if(NOT TARGET valet_car)
  return()
endif()

valet_add_test(NAME client_unit_test LABEL unit
  SOURCES control_law_test.cc navigator_test.cc obstruction_watch_test.cc battery_test.cc
  LIBS valet_car_law_trial valet_car_navigator valet_car_watch valet_sim_world)
