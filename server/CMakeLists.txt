# ngf-server (DESIGN §7): the gRPC service over the engine's Scene. ngf_server is the library
# (tests drive it in-process); ngf-server the binary.
file(GLOB NGF_SERVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
list(FILTER NGF_SERVER_SOURCES EXCLUDE REGEX ".*/main\\.cc$")
add_library(ngf_server STATIC ${NGF_SERVER_SOURCES})
target_include_directories(ngf_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                      PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ngf_server PUBLIC ngf_proto ngf_proto_convert ngf_scene ngf_sim ngf_graspness
                      PRIVATE gRPC::grpc++_reflection nlohmann_json::nlohmann_json
                              ngf::opencv Threads::Threads)
add_executable(ngf-server src/main.cc)
target_link_libraries(ngf-server PRIVATE ngf_server)
