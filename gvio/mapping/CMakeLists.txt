set(mapping_test_deps)
if(TARGET gvio_sim)
  list(APPEND mapping_test_deps gvio_sim)
endif()
gvio_module(NAME mapping
  SOURCES mapping_config.cpp triangulation.cpp gaussian.cpp gaussian_map.cpp gaussian_ply.cpp
          gaussian_mapper.cpp splat_renderer.cpp image_metrics.cpp map_evaluation.cpp
          map_experiment.cpp photometric_refine.cpp
  DEPS gvio_core gvio_io gvio_frontend ${OpenCV_LIBS}
  TEST_DEPS ${mapping_test_deps})
target_include_directories(gvio_mapping SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
