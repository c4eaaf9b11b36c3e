# valet-bench's live benchmarks (soak, control): their pure parts, and a
# short smoke run of each with real processes. Smoke runs check that a run
# completes and its report parses — never a timing.
if(NOT TARGET valet-bench OR NOT TARGET valet_bench_live)
  return()
endif()

valet_add_test(NAME bench_live_unit_test LABEL unit
  SOURCES live_unit_test.cc
  LIBS valet_bench_live valet_sim_server)

valet_add_test(NAME bench_live_smoke_test LABEL integration TIMEOUT 600
  SOURCES live_smoke_test.cc
  LIBS valet_bench_processes nlohmann_json::nlohmann_json)
target_compile_definitions(bench_live_smoke_test PRIVATE
  VALET_BENCH_BIN="$<TARGET_FILE:valet-bench>"
  VALET_BENCH_SCRATCH="${CMAKE_CURRENT_BINARY_DIR}/scratch")
add_dependencies(bench_live_smoke_test valet-bench valet-server valet-sim valet-car)

# valet-bench lotday: a small parking day and rush, both pick-up policies.
valet_add_test(NAME bench_lotday_smoke_test LABEL integration TIMEOUT 60
  SOURCES lotday_smoke_test.cc
  LIBS valet_bench_processes)
target_compile_definitions(bench_lotday_smoke_test PRIVATE
  VALET_BENCH_BIN="$<TARGET_FILE:valet-bench>"
  VALET_BENCH_SCRATCH="${CMAKE_CURRENT_BINARY_DIR}/scratch")
add_dependencies(bench_lotday_smoke_test valet-bench)
