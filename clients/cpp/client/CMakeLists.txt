# The C++ client library of ngf-server (typed calls, deadlines, retry with backoff).
add_library(ngf_client STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/client.cc)
target_include_directories(ngf_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ngf_client PUBLIC ngf_proto ngf_proto_convert ngf_core ngf_io gRPC::grpc++)
