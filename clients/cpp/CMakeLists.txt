add_subdirectory(client)
add_subdirectory(bridges)
add_subdirectory(active_grasp)

# The `ngf` command-line tool. Subcommand implementations live in a library so
# tests can drive them.
file(GLOB NGF_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
list(FILTER NGF_CLI_SOURCES EXCLUDE REGEX ".*/main\\.cc$")
add_library(ngf_cli_lib STATIC ${NGF_CLI_SOURCES})
target_include_directories(ngf_cli_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ngf_cli_lib PUBLIC ngf_engine ngf_server ngf_active_grasp PRIVATE TBB::tbb)
if(TARGET ngf_bench_lib)
  target_link_libraries(ngf_cli_lib PUBLIC ngf_bench_lib)
endif()
target_compile_definitions(ngf_cli_lib PRIVATE NGF_DEFAULT_SHARED_DIR="${NGF_SHARED_DIR}"
                                               NGF_VERSION="${PROJECT_VERSION}")
add_executable(ngf src/main.cc)
target_link_libraries(ngf PRIVATE ngf_cli_lib)
