# The engine: one static library per module (DESIGN §2), linked only to the modules above it.
# NGF_MODULES lists them lowest first; NGF_DEPS_<module> is each module's allowed engine
# dependencies, used both for linking and by the layering test (cmake/check_layering.cmake),
# which fails when a source includes a header of a module it may not use.

set(NGF_MODULES core io geometry field render mapping graspness grasp planning sim eval scene
    active CACHE INTERNAL "engine modules, lowest first")
set(NGF_DEPS_core "" CACHE INTERNAL "")
set(NGF_DEPS_io core CACHE INTERNAL "")
set(NGF_DEPS_geometry core CACHE INTERNAL "")
set(NGF_DEPS_field core io CACHE INTERNAL "")
set(NGF_DEPS_render core geometry CACHE INTERNAL "")
set(NGF_DEPS_mapping core geometry field render CACHE INTERNAL "")
set(NGF_DEPS_graspness core io CACHE INTERNAL "")
set(NGF_DEPS_grasp core geometry io CACHE INTERNAL "")
set(NGF_DEPS_planning core geometry CACHE INTERNAL "")
set(NGF_DEPS_sim core geometry grasp graspness io CACHE INTERNAL "")
set(NGF_DEPS_eval core geometry grasp io mapping sim CACHE INTERNAL "")
set(NGF_DEPS_scene core eval field geometry grasp graspness io mapping planning sim CACHE INTERNAL "")
set(NGF_DEPS_active core eval geometry grasp graspness io mapping planning scene sim
    CACHE INTERNAL "")

# ngf_module(<name> SOURCES … [KERNELS …] [PUBLIC_LIBS …] [PRIVATE_LIBS …])
function(ngf_module name)
  cmake_parse_arguments(M "" "" "SOURCES;KERNELS;PUBLIC_LIBS;PRIVATE_LIBS" ${ARGN})
  set(target ngf_${name})
  list(TRANSFORM M_SOURCES PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/)
  if(M_SOURCES)
    add_library(${target} STATIC ${M_SOURCES})
    set(scope PUBLIC)
  else()
    add_library(${target} INTERFACE)
    set(scope INTERFACE)
  endif()
  target_include_directories(${target} ${scope} ${CMAKE_CURRENT_SOURCE_DIR}/include)
  if(M_SOURCES)
    target_include_directories(${target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  endif()
  set(deps "")
  foreach(dep ${NGF_DEPS_${name}})
    list(APPEND deps ngf_${dep})
  endforeach()
  target_link_libraries(${target} ${scope} ${deps} ${M_PUBLIC_LIBS})
  if(M_PRIVATE_LIBS)
    target_link_libraries(${target} PRIVATE ${M_PRIVATE_LIBS})
  endif()
  if(M_KERNELS)
    list(TRANSFORM M_KERNELS PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/src/${name}/)
    ngf_add_kernels(${target} ${M_KERNELS})
  endif()
endfunction()

ngf_module(core
  SOURCES colormap.cc cpu.cc depth_units.cc intrinsics.cc random.cc rgbd_frame.cc se3.cc warning.cc
          sdf_grid.cc status.cc triangle_mesh.cc
  PUBLIC_LIBS Eigen3::Eigen absl::status absl::statusor absl::strings absl::str_format
              absl::span)
target_compile_definitions(ngf_core PUBLIC EIGEN_MPL2_ONLY)
ngf_module(io
  SOURCES file.cc file_util.cc graspnet_scene.cc image_io.cc json.cc npy.cc obj.cc ply.cc
          sdf_file.cc
  PRIVATE_LIBS ngf::opencv nlohmann_json::nlohmann_json tinyxml2::tinyxml2)
ngf_module(geometry
  SOURCES farthest_point.cc marching_cubes.cc marching_cubes_tables.cc mesh_ops.cc point_index.cc
          ray_caster.cc sdf_from_mesh.cc
  PUBLIC_LIBS TBB::tbb
  PRIVATE_LIBS embree Threads::Threads)
ngf_module(field
  SOURCES feature_planes.cc field.cc field_config.cc field_io.cc folded_branch.cc mlp.cc
          seeded_planes.cc
          sparse_adam.cc kernels/dispatch.cc
  KERNELS kernels/tile_kernels.cc kernels/gradient_kernels.cc kernels/folded_kernels.cc
          kernels/adam_kernels.cc
  PUBLIC_LIBS TBB::tbb)
ngf_module(render
  SOURCES losses.cc ray_uncertainty.cc rays.cc samplers.cc volume.cc kernels/dispatch.cc
  KERNELS kernels/volume_kernels.cc)
ngf_module(mapping
  SOURCES dense_render.cc field_mesh.cc keyframes.cc mapper.cc near_surface_render.cc
          surface_hit_render.cc train_batch.cc train_tile.cc
  PUBLIC_LIBS TBB::tbb)
ngf_module(graspness
  SOURCES depth_geometry.cc geometric_model.cc model_input.cc onnx_model.cc unet_runtime.cc
          kernels/dispatch.cc
  KERNELS kernels/conv_kernels.cc
  PRIVATE_LIBS ngf::opencv TBB::tbb)
# The shipped network (models/graspness_fcn.onnx) of this source tree; NGF_MODEL_DIR overrides.
target_compile_definitions(ngf_graspness PRIVATE NGF_DEFAULT_MODEL_DIR="${PROJECT_SOURCE_DIR}/models")
ngf_module(grasp
  SOURCES antipodal.cc approach_views.cc grasp.cc grasp_detector.cc grasp_labels.cc grasp_seeds.cc gripper.cc
          nms.cc
  PUBLIC_LIBS TBB::tbb)
ngf_module(planning SOURCES candidates.cc information_gain.cc ranking.cc rear_side_gain.cc)
ngf_module(sim
  SOURCES graspnet_export.cc graspnet_models.cc graspness_dataset.cc ground_truth.cc ground_truth_mesh.cc
          ground_truth_model.cc object_library.cc
          perception_space.cc rgbd_sensor.cc scene_generator.cc sim_world.cc support_polygon.cc
  PUBLIC_LIBS TBB::tbb)
ngf_module(eval
  SOURCES auroc.cc detection_score.cc dexnet_contacts.cc eval_scene.cc evaluator.cc
          mapping_quality.cc
  PUBLIC_LIBS TBB::tbb)
ngf_module(scene
  SOURCES geometry_graspness.cc plan_baselines.cc plan_next.cc scene.cc scene_state.cc sim_mapping.cc
  PUBLIC_LIBS TBB::tbb
  PRIVATE_LIBS absl::hash)

ngf_module(active SOURCES episode.cc episode_io.cc episode_report.cc trajectory_svg.cc)

# Every module, for programs that use the whole engine (the CLI, tests, benchmarks).
add_library(ngf_engine INTERFACE)
foreach(m ${NGF_MODULES})
  target_link_libraries(ngf_engine INTERFACE ngf_${m})
endforeach()
