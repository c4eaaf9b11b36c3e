file(GLOB migration_files CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/migrations/[0-9]*.sql")
set(embedded "${CMAKE_CURRENT_BINARY_DIR}/bundled_migrations.cc")
add_custom_command(
  OUTPUT "${embedded}"
  COMMAND ${CMAKE_COMMAND} "-DOUT=${embedded}" "-DDIR=${PROJECT_SOURCE_DIR}/migrations"
          -P "${PROJECT_SOURCE_DIR}/cmake/EmbedMigrations.cmake"
  DEPENDS ${migration_files} "${PROJECT_SOURCE_DIR}/cmake/EmbedMigrations.cmake"
  COMMENT "Embedding migrations/*.sql")

add_library(valet_store STATIC
  records.cc
  sqlite_db.cc
  migrations.cc
  sqlite_store.cc
  "${embedded}")
target_include_directories(valet_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_store PUBLIC valet_common SQLite::SQLite3)
valet_target_defaults(valet_store)
