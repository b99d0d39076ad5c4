# libFuzzer targets for every reader (DESIGN §9), built with clang when NGF_BUILD_FUZZ is on (the
# whole tree then carries -fsanitize=address,undefined,fuzzer-no-link; see the top-level file).
# scripts/fuzz.sh configures, builds, seeds and runs them. ngf_fuzz_seeds writes the seed corpora
# with ngf's own writers.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "NGF_BUILD_FUZZ needs clang (libFuzzer); configure with CXX=clang++-14")
endif()

add_library(ngf_fuzz_util STATIC fuzz_util.cc)
target_include_directories(ngf_fuzz_util PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

# ngf_fuzzer(<name> LIBS …): <name>_fuzzer from <name>_fuzzer.cc.
function(ngf_fuzzer name)
  cmake_parse_arguments(F "" "" "LIBS;SOURCES" ${ARGN})
  add_executable(${name}_fuzzer ${name}_fuzzer.cc ${F_SOURCES})
  target_link_libraries(${name}_fuzzer PRIVATE ngf_fuzz_util ${F_LIBS})
  target_link_options(${name}_fuzzer PRIVATE -fsanitize=fuzzer)
  set_property(GLOBAL APPEND PROPERTY NGF_FUZZERS ${name})
endfunction()

ngf_fuzzer(ply LIBS ngf_io)
ngf_fuzzer(obj LIBS ngf_io)
ngf_fuzzer(sdf LIBS ngf_io)
ngf_fuzzer(npy LIBS ngf_io ngf_grasp)
ngf_fuzzer(json LIBS ngf_io ngf_sim)
ngf_fuzzer(xml LIBS ngf_io)
ngf_fuzzer(png LIBS ngf_io)
ngf_fuzzer(graspnet LIBS ngf_io)
ngf_fuzzer(scene_state LIBS ngf_scene)
ngf_fuzzer(label_cache LIBS ngf_grasp)
ngf_fuzzer(episode_csv LIBS ngf_active)
ngf_fuzzer(request LIBS ngf_proto_convert)
ngf_fuzzer(onnx LIBS ngf_graspness)
ngf_fuzzer(flags SOURCES ${CMAKE_SOURCE_DIR}/clients/cpp/src/args.cc LIBS ngf_core)
target_include_directories(flags_fuzzer PRIVATE ${CMAKE_SOURCE_DIR}/clients/cpp/include)

add_executable(ngf_fuzz_seeds make_seeds.cc)
target_link_libraries(ngf_fuzz_seeds PRIVATE ngf_fuzz_util ngf_engine ngf_proto_convert)
# The onnx target's seeds are the contract-test networks of tests/data/graspness.
target_compile_definitions(ngf_fuzz_seeds PRIVATE
                           NGF_GRASPNESS_TEST_NETS="${CMAKE_SOURCE_DIR}/tests/data/graspness")

get_property(fuzzers GLOBAL PROPERTY NGF_FUZZERS)
add_custom_target(ngf_fuzzers DEPENDS ngf_fuzz_seeds)
foreach(f ${fuzzers})
  add_dependencies(ngf_fuzzers ${f}_fuzzer)
endforeach()
