# Test helpers shared across test folders. Only db_dump is a library here:
# process.cc and temp_dir.h are compiled or included by the folders that use them.
add_library(valet_db_dump STATIC db_dump.cc)
target_include_directories(valet_db_dump PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(valet_db_dump PUBLIC SQLite::SQLite3)
valet_target_defaults(valet_db_dump)
