# ngf_reference: the test-support library of reference implementations (DESIGN §9): slow,
# obviously-correct versions of the fast kernels that tests compare them with and benchmarks
# report beside them. Not part of the engine; the server does not link it.
add_library(ngf_reference STATIC
  src/field_optim.cc
  src/reference_field.cc)
target_include_directories(ngf_reference PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ngf_reference PUBLIC ngf_engine)
