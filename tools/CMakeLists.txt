# Developer and operator tools, each in its own folder.
foreach(dir lotgen valetctl)
  if(EXISTS "${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt")
    add_subdirectory(${dir})
  endif()
endforeach()
