# Tests mirror the source tree. Each folder registers its own executables with
# valet_add_test(... LABEL unit|integration|e2e ...).
# support/ and sim_adapter/ are added by the top-level CMakeLists.txt, before
# bench/: their helper libraries are linked by valet-bench as well.
foreach(dir common server/lot server/planner server/store server/ledger
            server/manager server/rpc server/metrics transport client tools bench e2e fuzz reliability docs)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

# ServerProcess (tests/server/rpc/server_process.cc) runs on the shared
# process runner. This line belongs beside valet_rpc_test_support in
# tests/server/rpc/CMakeLists.txt; it is here until that file's owner moves it.
if(TARGET valet_rpc_test_support)
  target_link_libraries(valet_rpc_test_support PUBLIC valet_test_process)
endif()
