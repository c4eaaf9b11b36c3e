# Test helpers shared across test folders. The top-level CMakeLists.txt adds
# this folder before bench/, so valet-bench links valet_test_process too.
add_library(valet_db_dump STATIC db_dump.cc)
target_include_directories(valet_db_dump PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_db_dump PUBLIC SQLite::SQLite3)
valet_target_defaults(valet_db_dump)

# The child-process runner (ChildProcess, RunProcess).
add_library(valet_test_process STATIC process.cc)
target_include_directories(valet_test_process PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_test_process PUBLIC Threads::Threads)
valet_target_defaults(valet_test_process)

valet_add_test(NAME support_process_test LABEL unit TIMEOUT 120
  SOURCES process_test.cc
  LIBS valet_test_process)

# A private PostgreSQL cluster for the tests (initdb, pg_ctl; see pg_cluster.h).
add_library(valet_pg_cluster STATIC pg_cluster.cc)
target_include_directories(valet_pg_cluster PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_pg_cluster PUBLIC valet_store GTest::gtest)
valet_target_defaults(valet_pg_cluster)
