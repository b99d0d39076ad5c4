# The active-grasp loop: camera + robot + ngf-server (ngf active-grasp).
add_library(ngf_active_grasp STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/active_grasp.cc)
target_include_directories(ngf_active_grasp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(ngf_active_grasp PUBLIC ngf_client ngf_bridges
                      PRIVATE nlohmann_json::nlohmann_json)
