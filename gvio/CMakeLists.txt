# Modules in dependency order (a module may use only those listed above it).
foreach(module core io eval sim frontend learned backend mapping pipeline ros report)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/CMakeLists.txt)
    add_subdirectory(${module})
  endif()
endforeach()
