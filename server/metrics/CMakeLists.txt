# valet_metrics: the metrics registry and the server's metrics (atomics, no
# gRPC, no HTTP), which the ledger and the RPC layer increment.
# valet_metrics_http: GET /metrics over cpp-httplib (common/http_listener.h),
# used only by valet-server's serving part.
add_library(valet_metrics STATIC registry.cc server_metrics.cc process_metrics.cc)
target_include_directories(valet_metrics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_metrics PUBLIC valet_domain valet_common)
valet_target_defaults(valet_metrics)

add_library(valet_metrics_http STATIC metrics_http.cc)
target_include_directories(valet_metrics_http PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_metrics_http PUBLIC valet_metrics valet_http_listener valet_common)
valet_target_defaults(valet_metrics_http)
