# Numerics only: Eigen and abseil, no I/O, no gRPC.
add_library(smoothd_core
  band_ldlt.cc
  bspline_basis.cc
  bspline_curve.cc
  bspline_fit.cc
  clip.cc
  kalman.cc
  metrics.cc
  moving_average.cc
)
target_include_directories(smoothd_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(smoothd_core PUBLIC Eigen3::Eigen absl::status absl::statusor absl::span
                                          absl::strings absl::str_format)
