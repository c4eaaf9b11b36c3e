add_library(valet_common STATIC status.cc caller_text.cc credential_files.cc random_id.cc text_table.cc
  work_queue.cc xml_escape.cc)
target_include_directories(valet_common PUBLIC ${PROJECT_SOURCE_DIR})
# RandomHexId draws from OpenSSL's RAND_bytes; no OpenSSL type is in a header.
target_link_libraries(valet_common PRIVATE OpenSSL::Crypto)
valet_target_defaults(valet_common)

# valet_http_listener: a cpp-httplib server on its own thread whose Stop is
# safe at any time (http_listener.h); valet-server's /metrics and valetctl's
# dashboard serve through it. Debian builds cpp-httplib as a library; its
# pkg-config file gives the defines (OpenSSL, zlib, brotli) the header must
# be compiled with to match.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB IMPORTED_TARGET GLOBAL cpp-httplib)
if(NOT HTTPLIB_FOUND)
  message(FATAL_ERROR "cpp-httplib is missing (valet-server --metrics-listen and valetctl "
                      "dashboard serve through it): apt-get install libcpp-httplib-dev")
endif()
add_library(valet_http_listener STATIC http_listener.cc)
target_include_directories(valet_http_listener PUBLIC ${PROJECT_SOURCE_DIR})
# PUBLIC: whoever writes the Routes includes <httplib.h> with the same defines.
target_link_libraries(valet_http_listener PUBLIC valet_common PkgConfig::HTTPLIB Threads::Threads)
valet_target_defaults(valet_http_listener)
