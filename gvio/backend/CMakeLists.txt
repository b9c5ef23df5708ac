gvio_module(NAME backend
  SOURCES preintegration.cpp manifold.cpp factors.cpp marginalization.cpp initializer.cpp
          window_solver.cpp
          backend_config.cpp estimator.cpp estimator_marginalization.cpp
  DEPS gvio_core Ceres::ceres
  TEST_DEPS gvio_sim)
# dataset.hpp includes <opencv2/core.hpp> (StereoFrame): headers only, no OpenCV libraries.
target_include_directories(gvio_backend PUBLIC ${OpenCV_INCLUDE_DIRS})
