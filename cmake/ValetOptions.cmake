# Warnings for Valet's own targets. Applied per target (valet_target_defaults)
# so third-party and generated code is not held to them.
function(valet_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
    -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Wunused -Woverloaded-virtual
    -Wimplicit-fallthrough)
  # GCC 12 at -O3 reports a false -Wrestrict inside libstdc++ for every
  # `"literal" + std::string` (GCC bugzilla 105651); with -Werror
  # that breaks Release builds, so the warning is off for GCC 12 only.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_GREATER_EQUAL 12
     AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    target_compile_options(${target} PRIVATE -Wno-restrict)
  endif()
  # Not -Wnull-dereference: at -O2 GCC 12 reports it inside library headers
  # (CLI11, libstdc++) where no null can occur, which -Werror turns into noise.
  if(VALET_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

if(VALET_SANITIZE AND VALET_TSAN)
  message(FATAL_ERROR "VALET_SANITIZE (ASan+UBSan) and VALET_TSAN cannot share a build")
endif()
if(VALET_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# ThreadSanitizer: Valet's own code is instrumented; the Debian gRPC and
# protobuf libraries are not, so the races it can see are the ones in Valet
# (tests/tsan.supp says what is left out and why).
if(VALET_TSAN)
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()

# One target per test label (valet-tests-unit, -integration, ...) that builds
# everything the tests of that label run, so a pass that runs only some
# labels builds only those (scripts/test's sanitizer passes). A test added
# with plain add_test names the targets it runs here.
function(valet_label_needs label)
  if(NOT TARGET valet-tests-${label})
    add_custom_target(valet-tests-${label})
  endif()
  add_dependencies(valet-tests-${label} ${ARGN})
endfunction()

# valet_add_test(NAME name LABEL unit|integration|e2e SOURCES ... LIBS ... [TIMEOUT s] [SERIAL] [TSAN])
# SERIAL: ctest runs it alone (a load test whose timing the others would skew).
# TSAN: built by valet-tests-tsan, for the ThreadSanitizer pass of
# scripts/test: the tests whose threads share Valet's state (in the test's
# process or in the valet-server it starts). That pass builds only these in
# build/tsan, where they are labelled `tsan`, and runs `ctest -L tsan`. The
# rest are left to the plain and ASan passes, to keep CI's time.
function(valet_add_test)
  cmake_parse_arguments(T "SERIAL;TSAN" "NAME;LABEL;TIMEOUT" "SOURCES;LIBS" ${ARGN})
  add_executable(${T_NAME} ${T_SOURCES})
  valet_target_defaults(${T_NAME})
  target_link_libraries(${T_NAME} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main Threads::Threads)
  include(GoogleTest)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  set(serial FALSE)
  if(T_SERIAL)
    set(serial TRUE)
  endif()
  valet_label_needs(${T_LABEL} ${T_NAME})
  set(label ${T_LABEL})
  if(T_TSAN)
    valet_label_needs(tsan ${T_NAME})
    # In a TSan build these are what the pass runs: `ctest -L tsan`.
    if(VALET_TSAN)
      set(label tsan)
    endif()
  endif()
  gtest_discover_tests(${T_NAME}
    PROPERTIES LABELS ${label} TIMEOUT ${T_TIMEOUT} RUN_SERIAL ${serial}
    DISCOVERY_TIMEOUT 60)
endfunction()
