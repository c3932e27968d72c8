add_executable(matfit main.cpp cmd_render.cpp cmd_fit.cpp cmd_demo.cpp cmd_study.cpp cmd_import.cpp cmd_compare.cpp cmd_export.cpp interrupt.cpp resume.cpp distribute.cpp tools.cpp checks.cpp)
target_link_libraries(matfit PRIVATE matfit::study matfit::export CLI11::CLI11 MPI::MPI_CXX matfit_warnings)
target_compile_definitions(matfit PRIVATE MATFIT_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes"
                                          MATFIT_TOOLS_DIR="${PROJECT_SOURCE_DIR}/tools")
set_target_properties(matfit PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
