# smoothctl: the command line and the file formats. Talks to smoothd over gRPC only.
add_library(smoothd_client_lib
  args.cc
  connection.cc
  demo.cc
  info_commands.cc
)
target_include_directories(smoothd_client_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(smoothd_client_lib PUBLIC smoothd_proto gRPC::grpc++ absl::status
  absl::statusor absl::strings absl::str_format absl::time absl::span)

add_executable(smoothctl smoothctl_main.cc)
target_link_libraries(smoothctl PRIVATE smoothd_client_lib)
