gvio_module(NAME eval
  SOURCES association.cpp ate.cpp eval_json.cpp svg_plot.cpp
  DEPS gvio_io gvio_core nlohmann_json::nlohmann_json)
