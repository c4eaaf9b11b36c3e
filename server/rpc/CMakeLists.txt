# valet_rpc: the gRPC edge of the server (Fleet and Admin services, sessions,
# heartbeat watchdog, event fan-out, the parking manager's port). The core
# libraries it wraps (lot, planner, ledger, manager) know nothing of gRPC.
add_library(valet_rpc STATIC
  access_policy.cc
  admin_audit_handlers.cc
  admin_dispatch_handlers.cc
  admin_query_handlers.cc
  admin_resync_handler.cc
  admin_takeover_handler.cc
  admin_verify_handler.cc
  admin_vertex_handlers.cc
  call_workers.cc
  car_planning.cc
  car_resync.cc
  convert.cc
  dispatch.cc
  drive_handler.cc
  drive_outbox.cc
  event_hub.cc
  heartbeat_watchdog.cc
  manager_port.cc
  map_handler.cc
  reflection_v1.cc
  reserve_handler.cc
  outlets.cc
  rpc_core.cc
  services.cc
  session_registry.cc
  standby_server.cc
  valet_server.cc
  vertex_report_handlers.cc
  waiting_calls.cc)
target_include_directories(valet_rpc PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_rpc
  PUBLIC valet_proto valet_grpc_std_protos valet_metrics valet_audit valet_ledger valet_manager valet_planner valet_lot valet_domain valet_common gRPC::grpc++
  PRIVATE gRPC::grpc++_reflection valet_metrics_http spdlog::spdlog OpenSSL::Crypto)
valet_target_defaults(valet_rpc)
target_compile_definitions(valet_rpc PRIVATE VALET_VERSION="${PROJECT_VERSION}")
