gvio_module(NAME backend
  SOURCES preintegration.cpp manifold.cpp factors.cpp marginalization.cpp initializer.cpp
          window_solver.cpp
          backend_config.cpp estimator.cpp estimator_init.cpp estimator_window.cpp
          estimator_residuals.cpp estimator_marginalization.cpp
  DEPS gvio_core Ceres::ceres
  TEST_DEPS gvio_testing)
