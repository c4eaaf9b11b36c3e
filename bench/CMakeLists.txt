# valet-bench: whole-system benchmarks (the SQLite floor, the ledger in
# process and through valet-server, the fleet model against the paper's
# locking) and valet-bench-micro (Google Benchmark). Benchmarks report
# figures; nothing here fails on timing.
if(NOT TARGET valet_ledger OR NOT TARGET valet_proto OR NOT TARGET valet-server
   OR NOT TARGET valet-sim OR NOT TARGET valet-car)
  message(STATUS "bench: valet_ledger, valet_proto, valet-server, valet-sim or valet-car missing; valet-bench not built")
  return()
endif()

add_library(valet_bench_support STATIC
  support/bundled_lots.cc
  support/latency.cc
  support/scratch_dir.cc
  support/table.cc)
target_include_directories(valet_bench_support PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_bench_support PUBLIC valet_lot valet_common)
valet_target_defaults(valet_bench_support)

add_library(valet_bench_ledger STATIC
  ledger/bench_routes.cc
  ledger/grpc_car.cc
  ledger/grpc_cycles.cc
  ledger/inprocess_cycles.cc
  ledger/ledger_bench.cc
  ledger/server_child.cc
  ledger/sqlite_floor.cc
  ledger/pg_floor.cc)
target_link_libraries(valet_bench_ledger PUBLIC valet_bench_support valet_ledger valet_store
  valet_proto gRPC::grpc++ SQLite::SQLite3 Threads::Threads)
valet_target_defaults(valet_bench_ledger)

add_library(valet_bench_fleet STATIC
  fleet/fleet_bench.cc
  fleet/fleet_sim.cc
  fleet/mission_script.cc
  fleet/paper_locking.cc
  fleet/svg_plot.cc
  fleet/valet_strategy.cc)
target_link_libraries(valet_bench_fleet PUBLIC valet_bench_support valet_ledger valet_store
  valet_planner Threads::Threads)
valet_target_defaults(valet_bench_fleet)

# `valet-bench lotday`: a parking day in simulated time over the real ledger
# and the real parking manager, with an in-process FleetPort.
add_library(valet_bench_lotday STATIC
  lotday/day_sim.cc
  lotday/demand.cc
  lotday/line_plot.cc
  lotday/lotday_bench.cc)
target_link_libraries(valet_bench_lotday PUBLIC valet_bench_support valet_ledger valet_store
  valet_manager valet_planner Threads::Threads)
valet_target_defaults(valet_bench_lotday)

# The live benchmarks (soak, control) run real valet-sim, valet-server and
# valet-car processes. They spawn them with support's ChildProcess and talk
# to the simulator with its SimClient (support/).
add_library(valet_bench_processes INTERFACE)
target_link_libraries(valet_bench_processes INTERFACE valet_process valet_sim_client)

add_library(valet_bench_live STATIC
  soak/live_lot.cc
  soak/log_scan.cc
  soak/proc_sample.cc
  soak/run_dir.cc
  soak/soak_bench.cc
  soak/traffic.cc
  control/control_bench.cc)
target_link_libraries(valet_bench_live PUBLIC valet_bench_support valet_bench_processes valet_proto
  gRPC::grpc++ nlohmann_json::nlohmann_json Threads::Threads)
valet_target_defaults(valet_bench_live)

# `valet-bench swarm`: synthetic cars (support's DriveSwarm) against a real
# valet-server child; the disk's commit floor comes from the ledger bench.
add_library(valet_bench_swarm STATIC
  swarm/health_probe.cc
  swarm/pair_lot.cc
  swarm/server_stats.cc
  swarm/swarm_bench.cc)
target_link_libraries(valet_bench_swarm PUBLIC valet_bench_support valet_bench_ledger valet_swarm
  valet_process valet_lot valet_grpc_std_protos gRPC::grpc++ Threads::Threads)
valet_target_defaults(valet_bench_swarm)

add_executable(valet-bench main.cc)
target_compile_definitions(valet-bench PRIVATE
  VALET_SERVER_BIN="$<TARGET_FILE:valet-server>"
  VALET_SIM_BIN="$<TARGET_FILE:valet-sim>"
  VALET_CAR_BIN="$<TARGET_FILE:valet-car>"
  VALET_BENCH_BINARY_DIR="${CMAKE_CURRENT_BINARY_DIR}")
target_link_libraries(valet-bench PRIVATE valet_bench_ledger valet_bench_fleet valet_bench_lotday
  valet_bench_live valet_bench_swarm CLI11::CLI11)
valet_target_defaults(valet-bench)
# Not a build dependency: the gRPC cells spawn valet-server, soak and control
# also valet-sim and valet-car (build them too, or pass --server/--sim/--car);
# the other sections run without them.

if(TARGET benchmark::benchmark)
  add_executable(valet-bench-micro micro/micro_bench.cc)
  target_link_libraries(valet-bench-micro PRIVATE valet_bench_support valet_audit valet_ledger valet_planner
    benchmark::benchmark)
  valet_target_defaults(valet-bench-micro)
else()
  message(STATUS "bench: Google Benchmark not found; valet-bench-micro not built")
endif()

# Smoke test: the benchmarks run and print their tables. Never timing.
add_test(NAME bench_smoke_fleet
  COMMAND valet-bench fleet --lots seed-16 --cars 5 --missions 2
          --svg ${CMAKE_CURRENT_BINARY_DIR}/out/smoke-fleet.svg --dir ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(bench_smoke_fleet PROPERTIES LABELS unit TIMEOUT 20
  PASS_REGULAR_EXPRESSION "\\| seed-16 \\|[^\n]*valet[^\n]*\n[^\n]*variant-4[^\n]*\n[^\n]*csharp[^\n]*\n[^\n]*semaphore[^\n]*\n[^\n]*next-vertex")
add_test(NAME bench_smoke_ledger
  COMMAND valet-bench ledger --seconds 0.2 --lots seed-16 --cars 1 --lengths 2
          --sections inprocess --dir ${CMAKE_CURRENT_BINARY_DIR}/tmp)
set_tests_properties(bench_smoke_ledger PROPERTIES LABELS unit TIMEOUT 20
  PASS_REGULAR_EXPRESSION "SQLite floor[^\n]*\n.*\\| seed-16 \\| disjoint")
valet_label_needs(unit valet-bench)
