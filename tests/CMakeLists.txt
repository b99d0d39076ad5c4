# One GoogleTest executable per folder under tests/ that holds *_test.cc files;
# ctest runs every test case (gtest_discover_tests). NGF_TEST_FOLDERS limits the build to some
# folders (the second CI tree builds only the kernel suites).
include(GoogleTest)
set(NGF_TEST_FOLDERS "" CACHE STRING
    "Test folders to build, relative to tests/ (e.g. engine/field;engine/render); empty: all")

add_library(ngf_testing STATIC testing/test_paths.cc testing/sphere_scene.cc testing/isa.cc
                           testing/cli_runner.cc)
target_include_directories(ngf_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(ngf_testing PUBLIC ngf_engine ngf_reference GTest::gtest)
target_compile_definitions(ngf_testing PRIVATE NGF_DEFAULT_SHARED_DIR="${NGF_SHARED_DIR}"
                                               NGF_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")

file(GLOB_RECURSE NGF_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
set(NGF_TEST_DIRS "")
foreach(src ${NGF_TEST_SOURCES})
  get_filename_component(dir ${src} DIRECTORY)
  list(APPEND NGF_TEST_DIRS ${dir})
endforeach()
list(REMOVE_DUPLICATES NGF_TEST_DIRS)

foreach(dir ${NGF_TEST_DIRS})
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${dir})
  if(NGF_TEST_FOLDERS AND NOT rel IN_LIST NGF_TEST_FOLDERS)
    continue()
  endif()
  string(REPLACE "/" "_" name ${rel})
  file(GLOB srcs CONFIGURE_DEPENDS ${dir}/*_test.cc)
  add_executable(${name}_test ${srcs})
  target_link_libraries(${name}_test PRIVATE ngf_testing ngf_engine GTest::gtest_main TBB::tbb)
  if(rel STREQUAL "clients")  # the CLI's commands, driven in-process
    target_link_libraries(${name}_test PRIVATE ngf_cli_lib GTest::gmock)
  endif()
  if(rel STREQUAL "server")  # ngf-server and its client over loopback
    target_link_libraries(${name}_test PRIVATE ngf_server ngf_client)
    target_compile_definitions(${name}_test PRIVATE
                               NGF_SERVER_BINARY="$<TARGET_FILE:ngf-server>")
    add_dependencies(${name}_test ngf-server)
  endif()
  if(rel STREQUAL "clients/active_grasp")  # the loop against a real server and fake devices
    target_link_libraries(${name}_test PRIVATE ngf_active_grasp ngf_server)
  endif()
  if(rel STREQUAL "clients/bridges")  # cameras and robots, against loopback fakes
    target_link_libraries(${name}_test PRIVATE ngf_bridges)
  endif()
  if(name STREQUAL "engine_core")
    string(REPLACE ";" "," isas "${NGF_KERNEL_ISAS}")
    target_compile_definitions(${name}_test PRIVATE NGF_TEST_KERNEL_ISAS="${isas}")
    # The kernels' vector math, compiled once per ISA into the test (simd_math_test.cc).
    ngf_add_kernels(${name}_test ${dir}/simd_math_kernels.cc)
  endif()
  gtest_discover_tests(${name}_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endforeach()

# The per-ISA kernel copies stay apart from the baseline code (tests/isa_isolation_test.sh):
# only meaningful when the rest of the build is baseline x86-64.
if(NGF_KERNEL_ISAS MATCHES "avx" AND NOT NGF_NATIVE AND NOT CMAKE_CXX_FLAGS MATCHES "-march"
   AND TARGET ngf AND TARGET engine_field_test)
  add_test(NAME IsaIsolation.KernelSymbolsAndBaselineCode
           COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/isa_isolation_test.sh ${CMAKE_BINARY_DIR}
                   $<TARGET_FILE:ngf> $<TARGET_FILE:engine_field_test>)
endif()

# The default build on older CPUs, emulated (tests/emulated_cpu_test.sh; skipped without QEMU).
if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$" AND NOT NGF_NATIVE
   AND NOT CMAKE_CXX_FLAGS MATCHES "-march" AND TARGET ngf AND TARGET engine_field_test)
  foreach(cpu_isa "Nehalem;generic" "Haswell;avx2")
    list(GET cpu_isa 0 cpu)
    list(GET cpu_isa 1 isa)
    set(graspness_test "")
    if(TARGET engine_graspness_test)
      set(graspness_test $<TARGET_FILE:engine_graspness_test>)
    endif()
    add_test(NAME EmulatedCpu.${cpu}RunsThe_${isa}_Kernels
             COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/emulated_cpu_test.sh ${cpu} ${isa}
                     $<TARGET_FILE:ngf> $<TARGET_FILE:engine_field_test> ${graspness_test})
    set_tests_properties(EmulatedCpu.${cpu}RunsThe_${isa}_Kernels PROPERTIES SKIP_RETURN_CODE 77)
  endforeach()
endif()

# The engine's module layering (DESIGN §2), from the same dependency table the build links by.
set(layering_args -DENGINE_DIR=${NGF_ENGINE_SOURCE_DIR})
string(REPLACE ";" "\\;" modules_arg "${NGF_MODULES}")
list(APPEND layering_args "-DMODULES=${modules_arg}")
foreach(m ${NGF_MODULES})
  string(REPLACE ";" "\\;" deps_arg "${NGF_DEPS_${m}}")
  list(APPEND layering_args "-DDEPS_${m}=${deps_arg}")
endforeach()
add_test(NAME Layering.EngineModulesIncludeOnlyLowerModules
         COMMAND ${CMAKE_COMMAND} ${layering_args} -P ${CMAKE_SOURCE_DIR}/cmake/check_layering.cmake)

if(TARGET clients_bridges_test AND TARGET ngf_realsense_standin_bridge)
  target_link_libraries(clients_bridges_test PRIVATE ngf_realsense_standin_bridge)
endif()

# A client generated from proto/ngf/v1/ngf.proto alone, in Python (python3-grpcio; the script
# generates its stubs at run time and re-runs itself under /usr/bin/python3 if the python3 found
# here lacks grpcio; 77 = skipped: no grpcio / protobuf / code generator).
if(TARGET ngf-server AND (NOT NGF_TEST_FOLDERS OR "server" IN_LIST NGF_TEST_FOLDERS))
  find_program(NGF_PYTHON3_EXECUTABLE NAMES python3)
  if(NGF_PYTHON3_EXECUTABLE)
    add_test(NAME PythonClient.CreateObservePlanDetect
             COMMAND ${NGF_PYTHON3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/server/python_client_test.py
                     --server $<TARGET_FILE:ngf-server> --proto-dir ${CMAKE_SOURCE_DIR}/proto)
    set_tests_properties(PythonClient.CreateObservePlanDetect PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120)
  endif()
endif()
