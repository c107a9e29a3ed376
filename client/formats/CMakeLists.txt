# The mocap file formats: owned by the formats work (see mocap_clip.h).
add_library(smoothd_formats STATIC
  mocap_clip.cc
  text_file.cc
  clip_checks.cc
  bvh_format.cc
  asf_skeleton.cc
  amc_format.cc
  csv_format.cc
  trc_format.cc
  mot_format.cc
  c3d_file.cc
  c3d_format.cc
  file_io.cc
  figure.cc
)
target_include_directories(smoothd_formats PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(smoothd_formats PUBLIC smoothd_proto absl::status absl::statusor absl::strings
  absl::str_format)
