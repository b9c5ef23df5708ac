# gvio_module(NAME name SOURCES ... DEPS ...)
#   One static library per module, target gvio_<name>, alias gvio::<name>; installed (with
#   `cmake --install`) into the export set gvioTargets as gvio::<name>.
#   Every <x>_test.cpp in the module folder is compiled into one test binary
#   gvio_<name>_tests, registered with ctest through gtest_discover_tests.
function(gvio_module)
  cmake_parse_arguments(M "" "NAME" "SOURCES;DEPS;TEST_DEPS" ${ARGN})
  set(target gvio_${M_NAME})
  add_library(${target} STATIC ${M_SOURCES})
  add_library(gvio::${M_NAME} ALIAS ${target})
  target_include_directories(${target} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
                                               $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  set_target_properties(${target} PROPERTIES EXPORT_NAME ${M_NAME})
  install(TARGETS ${target} EXPORT gvioTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  target_link_libraries(${target} PUBLIC ${M_DEPS})
  if(GVIO_BUILD_TESTS)
    file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
    if(tests)
      add_executable(${target}_tests ${tests})
      target_link_libraries(${target}_tests PRIVATE ${target} ${M_TEST_DEPS} GTest::gtest GTest::gtest_main)
      target_compile_definitions(${target}_tests PRIVATE
        GVIO_SHARED_DIR="${GVIO_SHARED_DIR}" GVIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        GVIO_BINARY_DIR="${CMAKE_BINARY_DIR}")
      set_target_properties(${target}_tests PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
      gtest_discover_tests(${target}_tests DISCOVERY_TIMEOUT 60
        PROPERTIES ENVIRONMENT "GVIO_SHARED_DIR=${GVIO_SHARED_DIR}")
    endif()
  endif()
endfunction()
