# The metrics registry and the server's metrics (unit); valet-server's
# /metrics scraped by Debian's real Prometheus (integration).
add_library(valet_exposition_grammar STATIC exposition_grammar.cc)
target_include_directories(valet_exposition_grammar PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_exposition_grammar PUBLIC valet_common)
valet_target_defaults(valet_exposition_grammar)

find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB_CLIENT REQUIRED IMPORTED_TARGET cpp-httplib)
valet_add_test(NAME metrics_test LABEL unit
  SOURCES metrics_test.cc
  LIBS valet_metrics valet_metrics_http valet_exposition_grammar PkgConfig::HTTPLIB_CLIENT)

# Debian's prometheus (scripts/install-deps); the test starts it itself.
find_program(VALET_PROMETHEUS prometheus)
find_program(VALET_PROMTOOL promtool)
if(NOT TARGET valet_rpc_test_support OR NOT TARGET valet-server)
  return()
endif()
if(NOT VALET_PROMETHEUS OR NOT VALET_PROMTOOL)
  message(WARNING "Debian package prometheus is missing: metrics_prometheus_test is not built. "
                  "apt-get install prometheus")
  return()
endif()
valet_add_test(NAME metrics_prometheus_test LABEL integration TIMEOUT 300
  SOURCES prometheus_test.cc
  LIBS valet_rpc_test_support valet_exposition_grammar PkgConfig::HTTPLIB_CLIENT
       nlohmann_json::nlohmann_json)
target_compile_definitions(metrics_prometheus_test PRIVATE VALET_PROMETHEUS_BIN="${VALET_PROMETHEUS}"
  VALET_PROMTOOL_BIN="${VALET_PROMTOOL}")
add_dependencies(metrics_prometheus_test valet-server)
