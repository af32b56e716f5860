cmake_minimum_required(VERSION 3.25)
project(texforge VERSION 0.1.0 DESCRIPTION "Meshes and photos to textured assets" LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TEXFORGE_TESTS "Build the GoogleTest suite" ON)
option(TEXFORGE_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(TEXFORGE_FUZZ "Build libFuzzer targets (needs clang)" OFF)
option(TEXFORGE_BENCH "Build benchmarks against peer libraries (bench/)" OFF)
# The Python module (python/, docs/python.md): on when Debian's pybind11-dev and python3-dev are
# found for /usr/bin/python3; never in the sanitizer or fuzz trees.
set(texforge_python_default OFF)
if(NOT TEXFORGE_SANITIZE AND NOT TEXFORGE_FUZZ)
  if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3)  # Debian's, not a pyenv python3 first on PATH
  endif()
  find_package(Python 3 QUIET COMPONENTS Interpreter Development.Module)
  if(Python_FOUND)
    set(PYBIND11_FINDPYTHON ON)
    find_package(pybind11 2.10 CONFIG QUIET)
    if(pybind11_FOUND)
      set(texforge_python_default ON)
    endif()
  endif()
endif()
option(TEXFORGE_PYTHON "Build the Python module texforge (python/)" ${texforge_python_default})
# The Python module (python/) links the static modules into a shared object, so they are built
# position-independent; the sanitizer and fuzz trees, which build no module, are not.
if(NOT TEXFORGE_SANITIZE AND NOT TEXFORGE_FUZZ)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-missing-field-initializers)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # GCC 12 reports impossible memcpy sizes for std::string concatenation (GCC bug 105329).
  add_compile_options(-Wno-restrict)
endif()
if(TEXFORGE_SANITIZE)
  # -g1: line tables only. Sanitizer reports keep file:line, and the build (the longest stage of
  # CI: Eigen, CGAL, OpenCV and CLI11 templates) skips full debug info (~30% of compile time on the
  # CGAL files, where it was measured first).
  # -O1: what the sanitizers' authors advise (reports stay readable, tests run fast enough); with
  # clang (scripts/test --sanitize) the whole sanitizer build is ~2.5x faster than GCC's at -O2.
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined -g1 -O1)
  add_link_options(-fsanitize=address,undefined)
endif()
if(TEXFORGE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "TEXFORGE_FUZZ needs clang (CXX=clang++)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=address,undefined)
endif()

# Third-party libraries (Debian 12 packages; see scripts/setup). Each is linked PRIVATE by the one
# module that uses it, so its headers never leak into texforge's public headers.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc photo)
# Image codecs, each used by one file of src/io (not OpenCV's imgcodecs: it loads ~100 libraries,
# GDAL and GDCM among them, into every process).
find_package(PNG REQUIRED)
find_package(ZLIB REQUIRED)  # src/io/image_png_write.cpp: parallel deflate of PNG strips
find_package(JPEG REQUIRED)
find_package(TIFF REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
find_library(STB_LIBRARY stb REQUIRED)  # Debian's libstb: stb_image, used to read BMP
find_package(TinyGLTF CONFIG REQUIRED)
# Compressed glTF (issue 14): meshoptimizer (EXT_meshopt_compression, io reads, optimize writes),
# libwebp (EXT_texture_webp; no CMake package on Debian: header and library), Draco
# (KHR_draco_mesh_compression, Debian libdraco-dev).
find_package(meshoptimizer REQUIRED)
find_path(WEBP_INCLUDE_DIR webp/encode.h REQUIRED)
find_library(WEBP_LIBRARY webp REQUIRED)
find_package(draco CONFIG REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(TBB REQUIRED)
find_package(Eigen3 3.4 CONFIG REQUIRED)
find_package(CGAL CONFIG REQUIRED)
find_package(embree 3 REQUIRED)
find_package(nanoflann CONFIG REQUIRED)  # kd-trees (weather/: appearance-manifold graph)
# CHOLMOD (SuiteSparse) has no CMake package on Debian 12: find the header and libraries.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
add_library(texforge_cholmod INTERFACE)
target_include_directories(texforge_cholmod SYSTEM INTERFACE ${CHOLMOD_INCLUDE_DIR})
target_link_libraries(texforge_cholmod INTERFACE ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY})

include(cmake/texforge_module.cmake)

add_subdirectory(src/core)
add_subdirectory(src/topology)
add_subdirectory(src/raster)
add_subdirectory(src/fuse)
add_subdirectory(src/io)
add_subdirectory(src/optimize)
add_subdirectory(src/unwrap)
add_subdirectory(src/raycast)
add_subdirectory(src/bake)
add_subdirectory(src/photo)
add_subdirectory(src/render)
add_subdirectory(src/web)
add_subdirectory(src/capture)
add_subdirectory(src/prepare)
add_subdirectory(src/weather)
add_subdirectory(src/edit)
add_subdirectory(src/pipeline)
add_subdirectory(src/apps)
if(TEXFORGE_PYTHON)
  if(NOT pybind11_FOUND)
    message(FATAL_ERROR "TEXFORGE_PYTHON needs pybind11-dev and python3-dev (scripts/setup)")
  endif()
  add_subdirectory(python)
endif()

if(TEXFORGE_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TEXFORGE_FUZZ)
  add_subdirectory(fuzz)
endif()
if(TEXFORGE_BENCH)
  add_subdirectory(bench)
endif()
