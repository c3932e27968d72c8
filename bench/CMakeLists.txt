add_executable(phong_benchmark phong_benchmark.cpp)
target_link_libraries(phong_benchmark PRIVATE matfit::fit benchmark::benchmark matfit_warnings)
target_compile_definitions(phong_benchmark PRIVATE MATFIT_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes")
