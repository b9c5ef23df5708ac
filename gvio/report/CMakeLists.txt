gvio_module(NAME report
  SOURCES html_report.cpp
  DEPS gvio_core gvio_io gvio_eval gvio_mapping nlohmann_json::nlohmann_json
  TEST_DEPS gvio_pipeline gvio_sim)
target_compile_definitions(gvio_report PRIVATE GVIO_VERSION="${PROJECT_VERSION}")
