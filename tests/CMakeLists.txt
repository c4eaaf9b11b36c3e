# Tests mirror the source tree. Each folder registers its own executables with
# valet_add_test(... LABEL unit|integration|e2e ...).
# support/ first: shared helper libraries the folders below link.
add_subdirectory(support)
foreach(dir common server/lot server/planner server/store server/ledger
            server/manager server/rpc sim_adapter transport client tools bench e2e fuzz reliability)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()
