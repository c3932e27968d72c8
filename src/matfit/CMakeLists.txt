# One library per module; dependencies point one way: optim depends on core only,
# fit joins render and optim, apps only wire.
function(matfit_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(matfit_${name} ${M_SOURCES})
  add_library(matfit::${name} ALIAS matfit_${name})
  target_include_directories(matfit_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(matfit_${name} PUBLIC ${M_DEPS} PRIVATE matfit_warnings ${M_PRIVATE_DEPS})
endfunction()

matfit_module(core
  SOURCES core/error.cpp core/file_util.cpp core/image.cpp core/json_reader.cpp core/parallel.cpp
  DEPS nlohmann_json::nlohmann_json
  PRIVATE_DEPS TBB::tbb OpenEXR::OpenEXR PkgConfig::STB PNG::PNG)

matfit_module(scene
  SOURCES scene/camera.cpp scene/diligent.cpp scene/mesh_io.cpp scene/scene_io.cpp
  DEPS matfit::core
  PRIVATE_DEPS assimp::assimp)

matfit_module(render
  SOURCES render/ambient.cpp render/dipole.cpp render/dipole_cache.cpp render/dipole_kernels.cpp render/dipole_model.cpp render/dipole_terms.cpp render/fresnel_basis.cpp render/irradiance.cpp render/material_io.cpp
          render/parameters.cpp render/phong.cpp render/phong_model.cpp render/plastic.cpp render/plastic_grid.cpp render/plastic_model.cpp render/plastic_quadrature.cpp render/presets.cpp
          render/ray_scene.cpp render/renderer.cpp render/single_scatter.cpp
  DEPS matfit::scene
  PRIVATE_DEPS embree Eigen3::Eigen)
# The plastic coating's grid (render/plastic_grid.h), computed at build time by its own program
# (the coating's quadrature alone, ~2 s on 2 cores) and compiled into plastic_grid.cpp.
find_package(Threads REQUIRED)
add_executable(matfit_plastic_grid_gen render/plastic_grid_gen.cpp render/plastic_quadrature.cpp)
target_include_directories(matfit_plastic_grid_gen PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_compile_options(matfit_plastic_grid_gen PRIVATE -fno-math-errno -fno-trapping-math)
target_link_libraries(matfit_plastic_grid_gen PRIVATE matfit_warnings Threads::Threads)
# A build tool: not instrumented in sanitizer builds (56 s instead of 2 under ASan), whose tests
# run the same quadrature instrumented in matfit_render.
target_compile_options(matfit_plastic_grid_gen PRIVATE -fno-sanitize=all)
target_link_options(matfit_plastic_grid_gen PRIVATE -fno-sanitize=all)
set(MATFIT_PLASTIC_GRID ${CMAKE_CURRENT_BINARY_DIR}/generated/plastic_grid.inc)
add_custom_command(OUTPUT ${MATFIT_PLASTIC_GRID}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/generated
  COMMAND matfit_plastic_grid_gen ${MATFIT_PLASTIC_GRID}
  DEPENDS matfit_plastic_grid_gen
  COMMENT "Computing the plastic coating's grid")
target_sources(matfit_render PRIVATE ${MATFIT_PLASTIC_GRID})
set_source_files_properties(render/plastic_grid.cpp PROPERTIES OBJECT_DEPENDS ${MATFIT_PLASTIC_GRID})
target_include_directories(matfit_render PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
# The fit path's float kernels (dipole_cache.cpp) vectorise only when sqrt needs no errno branch
# and selects may be if-converted; matfit neither reads errno nor traps on floating-point
# exceptions, so these change no result.
target_compile_options(matfit_render PRIVATE -fno-math-errno -fno-trapping-math)
# The highlight terms give the same bits vectorised over candidates and over records only when no
# product is fused into an addition (render/dipole_terms.cpp).
set_source_files_properties(render/dipole_terms.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)

matfit_module(optim
  SOURCES optim/evolution.cpp optim/ga.cpp optim/local.cpp optim/objective.cpp optim/profile.cpp optim/scalar.cpp optim/trace.cpp
  DEPS matfit::core
  PRIVATE_DEPS PkgConfig::NLOPT Pagmo::pagmo)

matfit_module(fit
  SOURCES fit/intervals.cpp fit/objective.cpp fit/parameter_space.cpp fit/phong_linear.cpp fit/plastic_linear.cpp fit/uncertainty.cpp
  DEPS matfit::render matfit::optim
  PRIVATE_DEPS Eigen3::Eigen)
# The same for the objective's per-block comparison (objective.cpp, block_distances), and no FMA
# contraction in its AVX2 clone, so that it gives bit for bit the scalar comparison's errors (the
# rest of the module is compiled for the baseline, which has no FMA to contract to).
target_compile_options(matfit_fit PRIVATE -fno-math-errno -fno-trapping-math -ffp-contract=off)

# Running a fit as a library call (FitOptions -> FitSummary): the plan, the search, the
# refinement, checkpoints, the outputs. The CLI, the demo, the study and the tests call it.
matfit_module(fitting
  SOURCES fitting/capture.cpp fitting/checkpoint.cpp fitting/fit.cpp fitting/model_choice.cpp fitting/plan.cpp fitting/report.cpp fitting/search.cpp fitting/summary.cpp
  DEPS matfit::fit)

# Export of materials and scenes to Blender, pbrt-v4, Mitsuba 3 and Mitsuba 0.6 (docs/export.md).
matfit_module(export
  SOURCES export/blender.cpp export/conversions.cpp export/export.cpp export/mitsuba.cpp export/pbrt.cpp
  DEPS matfit::render)

# The paper's GA study: jobs, their records and statistics (the CLI spreads them over MPI ranks).
matfit_module(study
  SOURCES study/study.cpp
  DEPS matfit::fitting)
