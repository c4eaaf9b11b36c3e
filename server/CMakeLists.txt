# The parking server: core libraries (no gRPC) first, then the RPC layer and
# the binary. Each module is a library with its public header beside its
# implementation.
foreach(dir domain lot planner audit store metrics ledger manager rpc)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()

if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/app/CMakeLists.txt")
  add_subdirectory(app)
endif()
