# Test helpers shared across test folders (what valet-bench uses as well
# lives in support/).
add_library(valet_db_dump STATIC db_dump.cc)
target_include_directories(valet_db_dump PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_db_dump PUBLIC SQLite::SQLite3)
valet_target_defaults(valet_db_dump)

valet_add_test(NAME support_process_test LABEL unit TIMEOUT 120
  SOURCES process_test.cc
  LIBS valet_process)

# A private PostgreSQL cluster for the tests (initdb, pg_ctl; see pg_cluster.h).
add_library(valet_pg_cluster STATIC pg_cluster.cc)
target_include_directories(valet_pg_cluster PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_pg_cluster PUBLIC valet_store GTest::gtest)
valet_target_defaults(valet_pg_cluster)
