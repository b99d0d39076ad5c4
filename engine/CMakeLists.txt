# libngf_engine: every engine module (include/ngf/<module>, src/<module>).
file(GLOB_RECURSE NGF_ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cc)
add_library(ngf_engine STATIC ${NGF_ENGINE_SOURCES})
target_include_directories(ngf_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ngf_engine
  PUBLIC Eigen3::Eigen absl::status absl::statusor absl::strings absl::str_format absl::span
  PRIVATE embree TBB::tbb ngf::opencv Threads::Threads)
target_compile_definitions(ngf_engine PUBLIC EIGEN_MPL2_ONLY)
