cmake_minimum_required(VERSION 3.25)
project(valet VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(VALET_WERROR "Treat warnings as errors (the CI build sets this)" OFF)
option(VALET_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VALET_TSAN "Build with ThreadSanitizer" OFF)

include(cmake/ValetOptions.cmake)
include(CTest)

find_package(Threads REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(OpenSSL REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(spdlog CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(Eigen3 CONFIG REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark CONFIG QUIET)
find_package(Protobuf CONFIG QUIET)
if(NOT Protobuf_FOUND)
  find_package(Protobuf REQUIRED)
endif()
find_package(gRPC CONFIG REQUIRED)

# Where the bundled lots and migrations live, so binaries and tests find them
# without being told (they can always be overridden by flags).
set(VALET_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}")
add_compile_definitions(VALET_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# Modules are added when present so that each can be built on its own.
# support/ holds what tests and valet-bench both run on (the process
# runner, the simulator client); tests/ comes after bench, whose targets
# its bench folder tests.
foreach(dir common proto server sim_adapter support transport client tools bench tests)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()
