gvio_module(NAME pipeline
  SOURCES system_config.cpp runner.cpp report.cpp progress.cpp health.cpp prefetch_reader.cpp
  DEPS gvio_core gvio_io gvio_eval gvio_frontend gvio_backend gvio_mapping nlohmann_json::nlohmann_json spdlog::spdlog
  TEST_DEPS gvio_sim gvio_testing)

# ThreadSanitizer on the pipeline's own threads (ctest tsan.pipeline, so `make test` and CI run
# it): the pipeline sources (front-end and back-end threads joined by the bounded queue, the
# prefetch reader's thread, the stop flag, error hand-over) built a second time with
# -fsanitize=thread and linked with the ordinary modules, and the thread tests run against
# them. Accesses inside the other modules are not instrumented: each runs on one thread, and
# their data crosses threads only through the pipeline's queue and reader, which are. (A
# fully instrumented build would cost a second whole build in CI.)
option(GVIO_TSAN_PIPELINE_TESTS "Build and run the pipeline's thread tests under ThreadSanitizer" ON)
if(GVIO_BUILD_TESTS AND GVIO_TSAN_PIPELINE_TESTS AND NOT GVIO_SANITIZE AND NOT GVIO_FUZZ
   AND TARGET gvio_sim)
  get_target_property(pipeline_sources gvio_pipeline SOURCES)
  add_library(gvio_pipeline_tsan STATIC ${pipeline_sources})
  target_include_directories(gvio_pipeline_tsan PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(gvio_pipeline_tsan PUBLIC gvio_core gvio_io gvio_eval gvio_frontend
                        gvio_backend gvio_mapping nlohmann_json::nlohmann_json spdlog::spdlog)
  target_compile_options(gvio_pipeline_tsan PRIVATE -fsanitize=thread -g)
  add_executable(gvio_pipeline_tsan_tests bounded_queue_test.cpp prefetch_reader_test.cpp
                 pipeline_test.cpp)
  target_compile_options(gvio_pipeline_tsan_tests PRIVATE -fsanitize=thread -g)
  target_link_options(gvio_pipeline_tsan_tests PRIVATE -fsanitize=thread)
  target_link_libraries(gvio_pipeline_tsan_tests PRIVATE gvio_pipeline_tsan gvio_sim gvio_testing GTest::gtest
                        GTest::gtest_main)
  target_compile_definitions(gvio_pipeline_tsan_tests PRIVATE
    GVIO_SHARED_DIR="${GVIO_SHARED_DIR}" GVIO_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    GVIO_BINARY_DIR="${CMAKE_BINARY_DIR}")
  set_target_properties(gvio_pipeline_tsan_tests PROPERTIES
                        RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tests)
  add_test(NAME tsan.pipeline COMMAND gvio_pipeline_tsan_tests
           "--gtest_filter=BoundedQueue.*:PrefetchReader.*:Pipeline.SequentialAndThreadedRunsAreBitIdentical:Pipeline.ReaderErrorEndsTheRunPartialWithItsMessage:Pipeline.InterruptedRunWritesValidPartialOutputs")
  # Any report fails the test (exit code 66).
  set_tests_properties(tsan.pipeline PROPERTIES TIMEOUT 900 ENVIRONMENT
    "TSAN_OPTIONS=halt_on_error=1:exitcode=66:second_deadlock_stack=1:suppressions=${CMAKE_CURRENT_SOURCE_DIR}/tsan.supp;GVIO_SHARED_DIR=${GVIO_SHARED_DIR}")
endif()
