# Camera and robot bridges (DESIGN §7): the devices the active-grasp loop drives.
# Every source under src/ belongs to ngf_bridges; the RealSense bridge is added only when
# librealsense2 is found at configure time (NGF_WITH_REALSENSE).
file(GLOB NGF_BRIDGE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
# realsense_camera.cc needs librealsense2 (or its test stand-in): added below, not by the glob.
list(FILTER NGF_BRIDGE_SOURCES EXCLUDE REGEX "/realsense_camera\\.cc$")
add_library(ngf_bridges STATIC ${NGF_BRIDGE_SOURCES})
target_include_directories(ngf_bridges PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                       PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(ngf_bridges PUBLIC ngf_core ngf_io ngf_sim Threads::Threads)

# RealSense (NGF_WITH_REALSENSE = AUTO, ON or OFF): with librealsense2 found, its bridge is part
# of ngf_bridges and NGF_HAVE_REALSENSE=1 tells the users of ngf_bridges.
string(TOUPPER "${NGF_WITH_REALSENSE}" NGF_WITH_REALSENSE_UPPER)
if(NOT NGF_WITH_REALSENSE_UPPER MATCHES "^(AUTO|ON|OFF)$")
  message(FATAL_ERROR "NGF_WITH_REALSENSE must be AUTO, ON or OFF, got '${NGF_WITH_REALSENSE}'")
endif()
set(NGF_HAVE_REALSENSE OFF)
if(NOT NGF_WITH_REALSENSE_UPPER STREQUAL "OFF")
  find_package(realsense2 CONFIG QUIET)
  if(realsense2_FOUND)
    set(NGF_HAVE_REALSENSE ON)
  elseif(NGF_WITH_REALSENSE_UPPER STREQUAL "ON")
    message(FATAL_ERROR "NGF_WITH_REALSENSE=ON but librealsense2 (realsense2Config.cmake) was not "
                        "found; install it or set realsense2_DIR, or use AUTO/OFF")
  endif()
endif()
if(NGF_HAVE_REALSENSE)
  target_sources(ngf_bridges PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/realsense_camera.cc)
  target_compile_definitions(ngf_bridges PUBLIC NGF_HAVE_REALSENSE=1)
  target_link_libraries(ngf_bridges PUBLIC realsense2::realsense2)
endif()
message(STATUS "ngf: RealSense camera bridge: ${NGF_HAVE_REALSENSE} (NGF_WITH_REALSENSE=${NGF_WITH_REALSENSE})")

# TEST-ONLY: the same bridge source built against the librealsense2 stand-in of the tests
# (tests/clients/bridges/rs2_standin: fake frames in memory), in the inline namespace
# ngf::bridges::standin so it can sit beside the real one. Never linked into the product.
if(NGF_BUILD_TESTS)
  set(NGF_RS2_STANDIN_DIR ${CMAKE_SOURCE_DIR}/tests/clients/bridges/rs2_standin)
  add_library(ngf_realsense_standin_bridge STATIC
              ${CMAKE_CURRENT_SOURCE_DIR}/src/realsense_camera.cc)
  target_include_directories(ngf_realsense_standin_bridge BEFORE PUBLIC ${NGF_RS2_STANDIN_DIR})
  target_compile_definitions(ngf_realsense_standin_bridge PUBLIC NGF_REALSENSE_STANDIN=1)
  target_link_libraries(ngf_realsense_standin_bridge PUBLIC ngf_bridges)
endif()
