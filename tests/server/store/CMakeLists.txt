# store_test and store_pg_test run on a private PostgreSQL cluster
# (tests/support/pg_cluster.h) next to SQLite files in temp dirs.
valet_add_test(NAME store_test LABEL unit
  SOURCES migrations_test.cc sqlite_audit_source_test.cc store_test.cc
  LIBS valet_store valet_pg_cluster)
target_include_directories(store_test PRIVATE ${PROJECT_SOURCE_DIR})

valet_add_test(NAME store_pg_test LABEL unit TIMEOUT 120
  SOURCES pg_store_test.cc
  LIBS valet_store valet_pg_cluster)
target_include_directories(store_pg_test PRIVATE ${PROJECT_SOURCE_DIR})

valet_add_test(NAME wal_checkpointer_test LABEL unit TSAN
  SOURCES wal_checkpointer_test.cc
  LIBS valet_store)
target_include_directories(wal_checkpointer_test PRIVATE ${PROJECT_SOURCE_DIR})
