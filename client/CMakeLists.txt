# smoothctl: the command line and the file formats. Talks to smoothd over gRPC only.
add_subdirectory(formats)

add_library(smoothd_client_lib
  args.cc
  command_line.cc
  connection.cc
  demo.cc
  info_commands.cc
  results_table.cc
)
# Until the formats library lands: compile-checked only (cmake --build . --target smoothd_client_wip).
add_library(smoothd_client_wip OBJECT EXCLUDE_FROM_ALL clip_request.cc filter_flags.cc
  smooth_command.cc stream_command.cc study_command.cc svg_plot.cc)
target_include_directories(smoothd_client_wip PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(smoothd_client_wip PRIVATE smoothd_proto gRPC::grpc++ absl::status
  absl::statusor absl::strings absl::str_format absl::time absl::span)
target_include_directories(smoothd_client_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(smoothd_client_lib PUBLIC smoothd_proto gRPC::grpc++ absl::status
  absl::statusor absl::strings absl::str_format absl::time absl::span)

add_executable(smoothctl smoothctl_main.cc)
target_link_libraries(smoothctl PRIVATE smoothd_client_lib)
target_link_libraries(smoothd_client_lib PUBLIC smoothd_formats)
