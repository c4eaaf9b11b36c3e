valet_add_test(NAME common_status_test LABEL unit
  SOURCES status_test.cc
  LIBS valet_common)

valet_add_test(NAME common_credential_files_test LABEL unit
  SOURCES credential_files_test.cc
  LIBS valet_common)

valet_add_test(NAME common_http_listener_test LABEL unit TSAN
  SOURCES http_listener_test.cc
  LIBS valet_http_listener)

valet_add_test(NAME common_text_table_test LABEL unit
  SOURCES text_table_test.cc
  LIBS valet_common)

valet_add_test(NAME common_caller_text_test LABEL unit
  SOURCES caller_text_test.cc
  LIBS valet_common)

valet_add_test(NAME common_random_id_test LABEL unit
  SOURCES random_id_test.cc
  LIBS valet_common)

valet_add_test(NAME common_work_queue_test LABEL unit TSAN
  SOURCES work_queue_test.cc
  LIBS valet_common)
