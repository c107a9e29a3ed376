# Adapts the RPCs to core/: validation, limits, streaming, status codes. No math here. Each
# filter is one descriptor in filters/ (filters/filter.h; the registry is ResolvedFilter).
file(GLOB filter_descriptors CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/filters/*.cc)
add_library(smoothd_server_lib
  auth.cc
  capabilities.cc
  channel_plan.cc
  clip_session.cc
  offline_filter.cc
  rpc_log.cc
  server.cc
  service.cc
  status.cc
  stream_gaps.cc
  stream_session.cc
  stream_state.cc
  watchdog.cc
  worker_pool.cc
  ${filter_descriptors}
)
target_include_directories(smoothd_server_lib PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(smoothd_server_lib PUBLIC smoothd_core smoothd_proto smoothd_wire smoothd_version
  gRPC::grpc++ gRPC::grpc++_reflection absl::flat_hash_map absl::function_ref absl::time
  absl::strings)

add_executable(smoothd smoothd_main.cc)
target_link_libraries(smoothd PRIVATE smoothd_server_lib absl::flags absl::flags_parse
  absl::flags_usage)

# The filter catalog smoothctl is built with (client/filter_catalog.h): this build's
# GetCapabilities without its limits, written as a C++ source at build time.
add_executable(smoothd_filter_catalog filter_catalog_main.cc)
target_link_libraries(smoothd_filter_catalog PRIVATE smoothd_server_lib)
