# End-to-end: the user story and the paper's scenarios with real valet-sim,
# valet-server and valet-car processes on seed-16 at accelerated ticks.
if(NOT TARGET valet_process OR NOT TARGET valet-car)
  return()
endif()

add_library(valet_e2e_harness STATIC lot_harness.cc)
target_include_directories(valet_e2e_harness PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_e2e_harness PUBLIC valet_process valet_sim_test_support valet_transport
  valet_ledger valet_proto gRPC::grpc++ GTest::gtest)
target_compile_definitions(valet_e2e_harness PRIVATE
  VALET_SIM_BINARY="$<TARGET_FILE:valet-sim>"
  VALET_SERVER_BIN="$<TARGET_FILE:valet-server>"
  VALET_CAR_BIN="$<TARGET_FILE:valet-car>")
valet_target_defaults(valet_e2e_harness)
add_dependencies(valet_e2e_harness valet-server valet-sim valet-car)

valet_add_test(NAME e2e_test LABEL e2e TIMEOUT 120
  SOURCES user_story_test.cc precedence_test.cc obstruction_test.cc lost_car_test.cc
    pipelined_lane_test.cc rush_hour_test.cc
  LIBS valet_e2e_harness)

# Issue 20: a car off its corridor (valet-sim's place, a restarted simulator).
valet_add_test(NAME e2e_off_path_test LABEL integration TIMEOUT 300
  SOURCES off_path_test.cc
  LIBS valet_e2e_harness)

# Where robots can be: duplicate car processes, restart, ForceRelease (issues 22, 23).
valet_add_test(NAME e2e_presence_test LABEL e2e TIMEOUT 120
  SOURCES presence_test.cc
  LIBS valet_e2e_harness)

# Issue 17: three valet-servers on one PostgreSQL database (a private cluster),
# the active SIGKILLed twice while cars on missions drive.
# SERIAL: it SIGKILLs and SIGSTOPs servers against take-over bounds, and its
# load made RaceTest and PresenceTest time out beside it in a full ctest -j2.
valet_add_test(NAME e2e_failover_test LABEL e2e TIMEOUT 300 SERIAL
  SOURCES failover_test.cc
  LIBS valet_e2e_harness valet_pg_cluster)

# The same suites on the lot's other rule set, whole-path grants (issue 14):
# the harness writes pipelining = false into its copy of seed-16.
foreach(suite e2e_test e2e_presence_test)
  gtest_discover_tests(${suite} TEST_SUFFIX .whole_path TEST_LIST ${suite}_whole_path
    PROPERTIES LABELS e2e TIMEOUT 120 ENVIRONMENT VALET_E2E_PIPELINING=false
    DISCOVERY_TIMEOUT 60)
endforeach()
