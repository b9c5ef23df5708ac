# Test support: helpers that only tests and benchmarks use (simulated back-end input, ...).
# Their headers are found as "gvio_testing/..." through this target's include folder only, so
# a production target (gvio/, apps/) cannot include them; scripts/check_sizes.py also checks it.
add_library(gvio_testing INTERFACE)
add_library(gvio::testing ALIAS gvio_testing)
target_include_directories(gvio_testing INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(gvio_testing INTERFACE gvio_backend gvio_sim)
