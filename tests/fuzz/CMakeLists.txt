# Fuzz targets. Each NAME has tests/fuzz/NAME_fuzz.cc defining the libFuzzer
# entry LLVMFuzzerTestOneInput, and a checked-in seed corpus in corpus/NAME/.
#
#  - With clang, NAME_fuzzer is a libFuzzer binary (-fsanitize=fuzzer,address,
#    undefined) that scripts/fuzz builds in build/fuzz and runs for a bounded
#    time. The sources of the INSTRUMENT libraries are compiled into it again,
#    so that libFuzzer's coverage guidance sees the code under test.
#  - With any compiler, NAME_corpus_replay feeds every corpus file to the same
#    entry as an ordinary unit test.
function(valet_add_fuzz_target)
  cmake_parse_arguments(F "" "NAME" "INSTRUMENT;LIBS" ${ARGN})
  set(entry ${CMAKE_CURRENT_SOURCE_DIR}/${F_NAME}_fuzz.cc)

  add_executable(${F_NAME}_corpus_replay replay_main.cc ${entry})
  target_link_libraries(${F_NAME}_corpus_replay PRIVATE ${F_INSTRUMENT} ${F_LIBS})
  valet_target_defaults(${F_NAME}_corpus_replay)
  add_test(NAME ${F_NAME}_corpus_replay
    COMMAND ${F_NAME}_corpus_replay ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${F_NAME})
  set_tests_properties(${F_NAME}_corpus_replay PROPERTIES LABELS unit TIMEOUT 120)
  valet_label_needs(unit ${F_NAME}_corpus_replay)

  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    set(instrumented)
    foreach(lib ${F_INSTRUMENT})
      get_target_property(srcs ${lib} SOURCES)
      get_target_property(dir ${lib} SOURCE_DIR)
      foreach(src ${srcs})
        list(APPEND instrumented ${dir}/${src})
      endforeach()
    endforeach()
    add_executable(${F_NAME}_fuzzer ${entry} ${instrumented})
    target_include_directories(${F_NAME}_fuzzer PRIVATE ${PROJECT_SOURCE_DIR})
    target_compile_options(${F_NAME}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined
      -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
    target_link_options(${F_NAME}_fuzzer PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(${F_NAME}_fuzzer PRIVATE ${F_LIBS})
    valet_target_defaults(${F_NAME}_fuzzer)
  endif()
endfunction()

valet_add_fuzz_target(NAME protocol INSTRUMENT valet_sim_protocol LIBS valet_common)
valet_add_fuzz_target(NAME graph INSTRUMENT valet_lot LIBS valet_common)
valet_add_fuzz_target(NAME lotfile INSTRUMENT valet_lot LIBS valet_common tomlplusplus::tomlplusplus)
