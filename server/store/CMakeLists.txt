file(GLOB migration_files CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/migrations/[0-9]*.sql")
set(embedded "${CMAKE_CURRENT_BINARY_DIR}/bundled_migrations.cc")
add_custom_command(
  OUTPUT "${embedded}"
  COMMAND ${CMAKE_COMMAND} "-DOUT=${embedded}" "-DDIR=${PROJECT_SOURCE_DIR}/migrations"
          -P "${PROJECT_SOURCE_DIR}/cmake/EmbedMigrations.cmake"
  DEPENDS ${migration_files} "${PROJECT_SOURCE_DIR}/cmake/EmbedMigrations.cmake"
  COMMENT "Embedding migrations/*.sql")

# The PostgreSQL schema: the same steps in PostgreSQL's dialect.
file(GLOB pg_migration_files CONFIGURE_DEPENDS
     "${PROJECT_SOURCE_DIR}/migrations/postgresql/[0-9]*.sql")
set(pg_embedded "${CMAKE_CURRENT_BINARY_DIR}/bundled_pg_migrations.cc")
add_custom_command(
  OUTPUT "${pg_embedded}"
  COMMAND ${CMAKE_COMMAND} "-DOUT=${pg_embedded}"
          "-DDIR=${PROJECT_SOURCE_DIR}/migrations/postgresql"
          -DFUNC=BundledPgMigrations -DHEADER=server/store/pg_migrations.h
          -P "${PROJECT_SOURCE_DIR}/cmake/EmbedMigrations.cmake"
  DEPENDS ${pg_migration_files} "${PROJECT_SOURCE_DIR}/cmake/EmbedMigrations.cmake"
  COMMENT "Embedding migrations/postgresql/*.sql")

find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBPQ REQUIRED IMPORTED_TARGET libpq)

add_library(valet_store STATIC
  sqlite_db.cc
  migrations.cc
  sqlite_store.cc
  wal_checkpointer.cc
  pg_conn.cc
  pg_migrations.cc
  pg_store.cc
  pg_lease.cc
  open_store.cc
  "${embedded}"
  "${pg_embedded}")
target_include_directories(valet_store PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_store PUBLIC valet_audit valet_domain valet_common SQLite::SQLite3 PkgConfig::LIBPQ
  PRIVATE spdlog::spdlog)
valet_target_defaults(valet_store)
