set(frontend_deps gvio_core ${OpenCV_LIBS})
if(TARGET gvio_io)
  list(APPEND frontend_deps gvio_io)
endif()
gvio_module(NAME frontend
  SOURCES frontend_config.cpp dense_sampling.cpp grid_detector.cpp klt_tracker.cpp dis_flow.cpp
          stereo_matcher.cpp stereo_verifier.cpp frontend.cpp frontend_draw.cpp
  DEPS ${frontend_deps})
target_include_directories(gvio_frontend PUBLIC ${OpenCV_INCLUDE_DIRS})
