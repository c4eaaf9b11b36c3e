add_library(valet_planner STATIC distances.cc planner.cc)
target_link_libraries(valet_planner PUBLIC valet_lot)
valet_target_defaults(valet_planner)
