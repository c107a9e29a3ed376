# Adapts the RPCs to core/: validation, limits, streaming, status codes. No math here. Each
# filter is one descriptor in filters/ (filters/filter.h; the registry is ResolvedFilter).
file(GLOB filter_descriptors CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/filters/*.cc)
add_library(smoothd_server_lib
  auth.cc
  capabilities.cc
  channel_plan.cc
  clip_session.cc
  memory_budget.cc
  memory_pool.cc
  offline_filter.cc
  rotation_plan.cc
  rotation_set.cc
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
target_link_libraries(smoothd_server_lib PUBLIC smoothd_core smoothd_proto smoothd_core_proto smoothd_rpc_status
  smoothd_wire smoothd_version smoothd_metrics gRPC::grpc++ gRPC::grpc++_reflection
  gRPC::grpcpp_channelz absl::flat_hash_map absl::flat_hash_set absl::function_ref
  absl::random_random absl::time
  absl::strings)

# The Prometheus metrics (metrics.h): prometheus-cpp, and civetweb-cpp for the callback
# that hears why it could not listen.
add_library(smoothd_metrics metrics.cc)
target_include_directories(smoothd_metrics PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(smoothd_metrics PUBLIC gRPC::grpc++ absl::status absl::strings absl::time
  PRIVATE prometheus-cpp::core prometheus-cpp::pull civetweb::civetweb-cpp smoothd_version)

add_executable(smoothd smoothd_main.cc)
target_link_libraries(smoothd PRIVATE smoothd_server_lib absl::flags absl::flags_parse
  absl::flags_usage)

# The filter catalog smoothctl is built with (client/filter_catalog.h): this build's
# GetCapabilities without its limits, written as a C++ source at build time.
add_executable(smoothd_filter_catalog filter_catalog_main.cc)
target_link_libraries(smoothd_filter_catalog PRIVATE smoothd_server_lib)
