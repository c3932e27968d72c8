# The Python module (docs/python.md): pybind11 from Debian (pybind11-dev, python3-dev), built into
# build/python/matfit (PYTHONPATH=build/python), installed by `make install-python`.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)
# Debian's layout: PREFIX/lib/python3.X/dist-packages (on sys.path of /usr/bin/python3 for PREFIX /usr/local).
set(MATFIT_PYTHON_INSTALL_DIR lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages CACHE STRING "Where make install-python puts the package, under the prefix")
pybind11_add_module(_matfit NO_EXTRAS module.cpp)
target_link_libraries(_matfit PRIVATE matfit::fitting matfit::export matfit_warnings)
set(MATFIT_PYTHON_DIR ${PROJECT_BINARY_DIR}/python/matfit)
set_target_properties(_matfit PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${MATFIT_PYTHON_DIR})
add_custom_command(OUTPUT ${MATFIT_PYTHON_DIR}/__init__.py
                   COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/matfit/__init__.py
                           ${MATFIT_PYTHON_DIR}/__init__.py
                   DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/matfit/__init__.py)
add_custom_target(matfit_python ALL DEPENDS _matfit ${MATFIT_PYTHON_DIR}/__init__.py)

# make install-python: the package into Debian Python's site-packages under PREFIX.
install(TARGETS _matfit LIBRARY DESTINATION ${MATFIT_PYTHON_INSTALL_DIR}/matfit COMPONENT python EXCLUDE_FROM_ALL)
install(FILES matfit/__init__.py DESTINATION ${MATFIT_PYTHON_INSTALL_DIR}/matfit COMPONENT python EXCLUDE_FROM_ALL)
