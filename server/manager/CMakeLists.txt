# valet_manager: the parking manager (mission policy). A core library: no
# gRPC, no SQLite; it acts through the FleetPort the RPC layer implements.
add_library(valet_manager STATIC
  car_phase.cc
  manager_loop.cc
  parking_manager.cc
  parking_manager_durable.cc
  parking_manager_pickups.cc
  parking_manager_retry.cc
  parking_manager_shutdown.cc
  pickup_queue.cc
  pickup_routes.cc)
target_include_directories(valet_manager PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_manager PUBLIC valet_lot valet_planner valet_domain valet_common Threads::Threads)
valet_target_defaults(valet_manager)
