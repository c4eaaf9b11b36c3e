valet_add_test(NAME store_test LABEL unit
  SOURCES migrations_test.cc sqlite_store_test.cc
  LIBS valet_store)
target_include_directories(store_test PRIVATE ${PROJECT_SOURCE_DIR})
