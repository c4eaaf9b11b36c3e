add_library(valet_common STATIC status.cc credential_files.cc random_id.cc)
target_include_directories(valet_common PUBLIC ${PROJECT_SOURCE_DIR})
valet_target_defaults(valet_common)
