cmake_minimum_required(VERSION 3.25)
project(matfit VERSION 0.1.0 LANGUAGES CXX)

option(MATFIT_BUILD_TESTS "Build the GoogleTest suite" ON)
option(MATFIT_BUILD_BENCHMARKS "Build the Google Benchmark executables" ON)
set(MATFIT_SANITIZE "" CACHE STRING "Sanitizers to build with, e.g. address,undefined or thread")
option(MATFIT_BUILD_PYTHON "Build the Python module (pybind11; docs/python.md)" ON)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Every dependency is a Debian package (scripts/install-deps.sh); nothing is downloaded here.
# Python is Debian's (its numpy, matplotlib and pytest are the packages install-deps.sh installs),
# not whichever python3 comes first on PATH.
if(EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for and the tests run")
endif()
find_package(embree 3 REQUIRED CONFIG)
find_package(assimp REQUIRED CONFIG)
find_package(OpenEXR 3 REQUIRED CONFIG)
find_package(TBB REQUIRED CONFIG)
find_package(nlohmann_json 3 REQUIRED CONFIG)
find_package(CLI11 REQUIRED CONFIG)
find_package(PkgConfig REQUIRED)
pkg_check_modules(STB REQUIRED IMPORTED_TARGET stb)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt_cxx)
find_package(Pagmo REQUIRED CONFIG)
find_package(PNG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(MPI REQUIRED COMPONENTS CXX)

add_library(matfit_warnings INTERFACE)
target_compile_options(matfit_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wno-missing-field-initializers)

option(MATFIT_FUZZ "Build the libFuzzer targets under fuzz/ (clang; adds fuzzer instrumentation, ASan and UBSan)" OFF)
if(MATFIT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "MATFIT_FUZZ needs clang (CC=clang CXX=clang++): libFuzzer is part of clang")
  endif()
  set(MATFIT_SANITIZE "address,undefined,fuzzer-no-link")
  # Source paths relative to the checkout (__FILE__ in messages): the same binary, hence the same
  # inputs tried by scripts/fuzz.sh ci, wherever the checkout lies.
  add_compile_options(-ffile-prefix-map=${CMAKE_SOURCE_DIR}/=)
endif()

# Sanitizer builds (.ci/run, docs/reliability.md): any report fails the test that caused it.
if(MATFIT_SANITIZE)
  add_compile_options(-fsanitize=${MATFIT_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${MATFIT_SANITIZE})
  if(MATFIT_SANITIZE MATCHES "address")
    # Under ASan Eigen stops trusting malloc's 16-byte alignment and frees through its own
    # aligned allocator, while Debian's libpagmo (not instrumented) allocates its Eigen vectors with
    # plain malloc: pagmo::cmaes's inline destructor would then free them the wrong way. Keep
    # Eigen's normal (non-ASan) choice so both sides agree; the default build needs nothing.
    add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  endif()
  if(MATFIT_SANITIZE MATCHES "thread")
    add_compile_definitions(MATFIT_STD_THREADS)  # core/parallel.cpp: a backend TSan can see through
    add_compile_definitions(MATFIT_NO_TARGET_CLONES)  # core/fast_math.h: TSan and ifunc resolvers clash
  endif()
endif()

# The Python module links the libraries into a shared object: position-independent code, without
# semantic interposition so that calls inside the libraries inline exactly as before (results are
# bit-identical to a non-PIC build: tests/golden). Not in sanitizer builds (Python would need the
# sanitizer runtime preloaded).
if(MATFIT_SANITIZE)
  set(MATFIT_BUILD_PYTHON OFF)
endif()
if(MATFIT_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
endif()

add_subdirectory(src/matfit)
add_subdirectory(apps/matfit)
if(MATFIT_BUILD_PYTHON)
  add_subdirectory(python)
endif()
if(MATFIT_FUZZ)
  add_subdirectory(fuzz)
endif()

if(MATFIT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(MATFIT_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
