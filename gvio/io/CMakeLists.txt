gvio_module(NAME io
  SOURCES text_util.cpp image_io.cpp euroc_reader.cpp trajectory_io.cpp
  DEPS gvio_core ${OpenCV_LIBS})
