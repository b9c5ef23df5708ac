set(frontend_deps gvio_core ${OpenCV_LIBS})
if(TARGET gvio_io)
  list(APPEND frontend_deps gvio_io)
endif()
# The simulator's truth (exact correspondences) scores the front-end in its tests only.
set(frontend_test_deps)
if(TARGET gvio_sim)
  list(APPEND frontend_test_deps gvio_sim)
endif()
gvio_module(NAME frontend
  SOURCES frontend_config.cpp dense_sampling.cpp grid_detector.cpp lucas_kanade.cpp klt_tracker.cpp dis_flow.cpp
          stereo_matcher.cpp stereo_verifier.cpp frontend.cpp frontend_draw.cpp
  DEPS ${frontend_deps}
  TEST_DEPS ${frontend_test_deps})
target_include_directories(gvio_frontend SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
