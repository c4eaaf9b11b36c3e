# valet_metrics: the metrics registry and the server's metrics (atomics, no
# gRPC, no HTTP), which the ledger and the RPC layer increment.
# valet_metrics_http: GET /metrics over cpp-httplib (header-only, Debian's
# libcpp-httplib-dev), used only by valet-server's serving part.
add_library(valet_metrics STATIC registry.cc server_metrics.cc process_metrics.cc)
target_include_directories(valet_metrics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_metrics PUBLIC valet_store)
valet_target_defaults(valet_metrics)

# Debian builds cpp-httplib as a library; its pkg-config file gives the
# defines (OpenSSL, zlib, brotli) the header must be compiled with to match.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB IMPORTED_TARGET cpp-httplib)
if(NOT HTTPLIB_FOUND)
  message(FATAL_ERROR "cpp-httplib is missing (valet-server --metrics-listen serves through it): "
                      "apt-get install libcpp-httplib-dev")
endif()
add_library(valet_metrics_http STATIC metrics_http.cc)
target_include_directories(valet_metrics_http PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_metrics_http PUBLIC valet_metrics valet_common Threads::Threads
                      PRIVATE PkgConfig::HTTPLIB)
valet_target_defaults(valet_metrics_http)
