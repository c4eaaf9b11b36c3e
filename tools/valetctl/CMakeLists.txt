# valetctl: the operator CLI. Everything but main is a library so the unit
# tests link the formatting, time parsing and SVG rendering directly.
# The dashboard's page, embedded (cmake/EmbedDashboard.cmake).
file(GLOB dashboard_page CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/dashboard/page/*")
set(dashboard_assets "${CMAKE_CURRENT_BINARY_DIR}/dashboard_assets.cc")
add_custom_command(
  OUTPUT "${dashboard_assets}"
  COMMAND ${CMAKE_COMMAND} "-DOUT=${dashboard_assets}" "-DDIR=${CMAKE_CURRENT_SOURCE_DIR}/dashboard/page"
          -P "${PROJECT_SOURCE_DIR}/cmake/EmbedDashboard.cmake"
  DEPENDS ${dashboard_page} "${PROJECT_SOURCE_DIR}/cmake/EmbedDashboard.cmake"
  COMMENT "Embedding tools/valetctl/dashboard/page/*")

add_library(valetctl_lib STATIC
  admin_client.cc
  app.cc
  audit_commands.cc
  db_snapshot.cc
  dispatch_commands.cc
  lot_scene.cc
  output.cc
  png_render.cc
  proto_rows.cc
  query_commands.cc
  render_command.cc
  server_scene.cc
  svg_render.cc
  time_text.cc
  vertex_commands.cc
  watch_command.cc
  dashboard/dashboard_api.cc
  dashboard/dashboard_command.cc
  dashboard/http_routes.cc
  dashboard/live_feed.cc
  "${dashboard_assets}")
target_include_directories(valetctl_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valetctl_lib
  PUBLIC valet_proto valet_transport valet_audit valet_store valet_lot valet_domain valet_common gRPC::grpc++
         CLI11::CLI11 nlohmann_json::nlohmann_json fmt::fmt SQLite::SQLite3 Threads::Threads)
valet_target_defaults(valetctl_lib)
# The dashboard serves through cpp-httplib (common/http_listener.h).
target_link_libraries(valetctl_lib PUBLIC valet_http_listener)

add_executable(valetctl main.cc)
target_link_libraries(valetctl PRIVATE valetctl_lib)
valet_target_defaults(valetctl)

# render --png: librsvg + cairo when Debian's librsvg2-dev (which brings
# libcairo2-dev) is installed; without it, --png says which package to install.
# -DVALETCTL_PNG=OFF builds without it even when installed (to test that path).
option(VALETCTL_PNG "valetctl render --png through librsvg + cairo, when found" ON)
if(VALETCTL_PNG)
  find_package(PkgConfig QUIET)
  if(PkgConfig_FOUND)
    pkg_check_modules(RSVG IMPORTED_TARGET librsvg-2.0 cairo)
  endif()
endif()
if(RSVG_FOUND)
  target_link_libraries(valetctl_lib PRIVATE PkgConfig::RSVG)
  target_compile_definitions(valetctl_lib PUBLIC VALETCTL_HAVE_RSVG=1)
else()
  message(STATUS "valetctl render --png is disabled: VALETCTL_PNG=OFF or librsvg-2.0/cairo "
                 "not found "
                 "(apt-get install librsvg2-dev)")
endif()
