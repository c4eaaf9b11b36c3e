valet_add_test(NAME parking_manager_test LABEL unit
  SOURCES parking_manager_test.cc manager_loop_test.cc dispatch_retry_test.cc
    durable_state_test.cc pickup_policy_test.cc
  LIBS valet_manager GTest::gmock)
target_include_directories(parking_manager_test PRIVATE ${PROJECT_SOURCE_DIR})

# Ledger + manager together in simulated time: thousands of lot-days.
valet_add_test(NAME liveness_test LABEL unit TIMEOUT 900
  SOURCES liveness_test.cc sim_fleet.cc
  LIBS valet_manager valet_ledger valet_planner)
target_include_directories(liveness_test PRIVATE ${PROJECT_SOURCE_DIR})

# The pick-up queue under an operator's blocks, with only the events to go on.
valet_add_test(NAME rush_hour_test LABEL unit TIMEOUT 600
  SOURCES rush_hour_test.cc sim_fleet.cc
  LIBS valet_manager valet_ledger valet_planner)
target_include_directories(rush_hour_test PRIVATE ${PROJECT_SOURCE_DIR})
