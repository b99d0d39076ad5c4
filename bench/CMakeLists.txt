# Macro benchmarks (`ngf bench <name>`, RESULT lines) are a library linked into
# the CLI; micro-benchmarks (Google Benchmark) are separate executables.
file(GLOB NGF_MACRO_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/macro/*.cc)
add_library(ngf_bench_lib STATIC ${NGF_MACRO_BENCH_SOURCES})
target_include_directories(ngf_bench_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ngf_bench_lib PUBLIC ngf_engine PRIVATE ngf_reference ngf_server ngf_client
                      TBB::tbb)

if(NGF_BUILD_BENCH)
  file(GLOB NGF_MICRO_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/micro/*_benchmark.cc)
  foreach(src ${NGF_MICRO_BENCH_SOURCES})
    get_filename_component(name ${src} NAME_WE)
    add_executable(${name} ${src})
    target_link_libraries(${name} PRIVATE ngf_engine ngf_reference benchmark::benchmark benchmark::benchmark_main TBB::tbb)
    target_compile_definitions(${name} PRIVATE NGF_DEFAULT_SHARED_DIR="${NGF_SHARED_DIR}")
  endforeach()
endif()
