# ngf_reference: the test-support library of reference implementations (DESIGN §9): slow,
# obviously-correct versions of the fast kernels that tests compare them with and benchmarks
# report beside them. Not part of the engine; the server does not link it.
add_library(ngf_reference STATIC
  src/dexnet_contacts.cc
  src/farthest_point.cc
  src/field_optim.cc
  src/gradient_checker.cc
  src/ray_casts.cc
  src/reference_field.cc
  src/tile_loss.cc)
target_include_directories(ngf_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The reference ray casts read the ray caster's internals (engine/src/geometry) and call Embree.
target_include_directories(ngf_reference PRIVATE ${NGF_ENGINE_SOURCE_DIR}/src)
target_link_libraries(ngf_reference PUBLIC ngf_engine PRIVATE embree TBB::tbb)
