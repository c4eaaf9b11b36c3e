valet_add_test(NAME lot_test LABEL unit
  SOURCES generator_test.cc graph_file_test.cc lot_file_test.cc lot_test.cc lot_writer_test.cc
          policy_rules_test.cc summary_test.cc corridor_test.cc
  LIBS valet_lot GTest::gmock)

# valet-server as a process: exit codes and what an operator sees.
if(TARGET valet-server)
  foreach(case bundled default-lot broken-graph broken-toml)
    add_test(NAME valet_server_check_lot.${case}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/check_lot_test.sh $<TARGET_FILE:valet-server>
              ${PROJECT_SOURCE_DIR}/lots ${case})
    set_tests_properties(valet_server_check_lot.${case} PROPERTIES LABELS unit TIMEOUT 60)
  endforeach()
  valet_label_needs(unit valet-server)
endif()
