valet_add_test(NAME common_status_test LABEL unit
  SOURCES status_test.cc
  LIBS valet_common)
