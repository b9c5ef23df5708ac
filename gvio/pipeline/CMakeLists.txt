gvio_module(NAME pipeline
  SOURCES system_config.cpp runner.cpp report.cpp progress.cpp health.cpp prefetch_reader.cpp
  DEPS gvio_core gvio_io gvio_eval gvio_frontend gvio_backend gvio_mapping nlohmann_json::nlohmann_json spdlog::spdlog
  TEST_DEPS gvio_sim)
