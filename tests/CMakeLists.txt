# Tests mirror the source tree. Each folder registers its own executables with
# valet_add_test(... LABEL unit|integration|e2e ...).
# support/ and sim_adapter/ come first: the other folders link their helpers.
foreach(dir support sim_adapter common server/lot server/planner server/store server/ledger
            server/manager server/rpc server/metrics transport client tools bench e2e fuzz reliability docs)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

# ServerProcess (tests/server/rpc/server_process.cc) runs on the shared
# process runner. This line belongs beside valet_rpc_test_support in
# tests/server/rpc/CMakeLists.txt; it is here until that file's owner moves it.
if(TARGET valet_rpc_test_support)
  target_link_libraries(valet_rpc_test_support PUBLIC valet_process)
endif()

# rpc_security_startup_test compiles tests/support/process.cc, now empty:
# the runner moved to support/ (valet_process). The same holds for this
# line as for the one above: tests/server/rpc/CMakeLists.txt's owner should
# replace that source with `LIBS valet_process`, then delete both.
if(TARGET rpc_security_startup_test)
  target_link_libraries(rpc_security_startup_test PRIVATE valet_process)
endif()
