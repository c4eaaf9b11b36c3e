# Tests mirror the source tree. Each folder registers its own executables with
# valet_add_test(... LABEL unit|integration|e2e ...).
# support/ and sim_adapter/ come first: the other folders link their helpers.
foreach(dir support sim_adapter common server/lot server/planner server/audit server/store server/ledger
            server/manager server/rpc server/metrics transport client tools bench e2e fuzz reliability docs)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

