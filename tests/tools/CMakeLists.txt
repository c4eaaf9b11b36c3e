# valetctl tests: unit (formatting, times, scene, SVG) and integration (the
# valetctl binary against a real valet-server on port 0 with a temp database).
if(NOT TARGET valetctl_lib)
  return()
endif()

valet_add_test(NAME valetctl_unit_test LABEL unit
  SOURCES valetctl_unit_test.cc
  LIBS valetctl_lib SQLite::SQLite3)

if(NOT TARGET valet-server OR NOT TARGET valetctl OR NOT TARGET valet_rpc_test_support)
  return()
endif()

add_library(valetctl_test_support INTERFACE)
target_compile_definitions(valetctl_test_support INTERFACE
  VALET_SERVER_BIN="$<TARGET_FILE:valet-server>"
  VALETCTL_BIN="$<TARGET_FILE:valetctl>")
target_link_libraries(valetctl_test_support
  INTERFACE valet_process valet_rpc_test_support valet_proto gRPC::grpc++
            nlohmann_json::nlohmann_json GTest::gtest Threads::Threads)

valet_add_test(NAME valetctl_integration_test LABEL integration TIMEOUT 300
  SOURCES valetctl_query_test.cc valetctl_command_test.cc valetctl_audit_test.cc
          valetctl_render_test.cc
  LIBS valetctl_test_support SQLite::SQLite3)
add_dependencies(valetctl_integration_test valet-server valetctl)
# render --png is tested for its PNG when valetctl has librsvg, else for the
# message naming the package.
get_target_property(valetctl_defs valetctl_lib INTERFACE_COMPILE_DEFINITIONS)
if(valetctl_defs MATCHES "VALETCTL_HAVE_RSVG")
  target_compile_definitions(valetctl_integration_test PRIVATE VALETCTL_HAVE_RSVG=1)
endif()

# valetctl with TLS, client certificates and operator tokens (certificates
# made by the openssl CLI at test time).
if(TARGET valet_cert_test_support AND TARGET valet_transport)
  valet_add_test(NAME valetctl_security_test LABEL integration TIMEOUT 300
    SOURCES valetctl_security_test.cc
    LIBS valetctl_test_support valet_cert_test_support valet_transport)
  add_dependencies(valetctl_security_test valet-server valetctl)
endif()

# valet-server on PostgreSQL and valetctl's offline commands on its URI (a
# private cluster per run: tests/support/pg_cluster.h).
valet_add_test(NAME valetctl_pg_test LABEL integration TIMEOUT 300
  SOURCES valetctl_pg_test.cc
  LIBS valetctl_test_support valet_pg_cluster)
add_dependencies(valetctl_pg_test valet-server valetctl)

# The dashboard's HTTP API against a real valet-server, in process (issue 18).
valet_add_test(NAME dashboard_http_test LABEL unit
  SOURCES dashboard_http_test.cc
  LIBS valetctl_test_support valetctl_lib)
add_dependencies(dashboard_http_test valet-server)

# The dashboard in Debian's chromium, headless (issue 18): the e2e lot, the
# valetctl binary and node running tests/browser/dashboard_test.mjs. Node
# is looked up here; a missing one still builds the test, which then fails
# naming scripts/install-deps (it never skips).
# valet_e2e_harness is defined by tests/e2e, after this folder; the guard is
# the one tests/e2e uses for it.
if(TARGET valet_process AND TARGET valet-car)
  find_program(VALET_NODE node)
  if(NOT VALET_NODE)
    set(VALET_NODE /usr/bin/node)
  endif()
  valet_add_test(NAME dashboard_browser_test LABEL browser TIMEOUT 360
    SOURCES dashboard_browser_test.cc
    LIBS valet_e2e_harness valet_process)
  target_compile_definitions(dashboard_browser_test PRIVATE
    VALETCTL_BIN="$<TARGET_FILE:valetctl>" NODE_BIN="${VALET_NODE}")
  add_dependencies(dashboard_browser_test valetctl valet-server valet-sim valet-car)
endif()
