valet_add_test(NAME planner_test LABEL unit
  SOURCES planner_test.cc
  LIBS valet_planner GTest::gmock)
valet_add_test(NAME distances_test LABEL unit
  SOURCES distances_test.cc
  LIBS valet_planner)
