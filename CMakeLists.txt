cmake_minimum_required(VERSION 3.18)
project(texkit VERSION 0.1.0 LANGUAGES CXX)

option(TEXKIT_BUILD_TESTS "Build the unit and CLI tests" ON)
option(TEXKIT_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
# The libFuzzer target tests/fuzz (clang only): everything is built with
# -fsanitize=fuzzer-no-link,address,undefined, the target with fuzzer.
option(TEXKIT_FUZZ "Build the libFuzzer target (needs clang++)" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Every binary lands in one folder so tests and samples find them together.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

if(TEXKIT_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TEXKIT_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
                      -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(TEXKIT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenImageIO CONFIG REQUIRED)
find_package(OpenEXR CONFIG REQUIRED)
# Debian's OpenColorIO CMake config computes a wrong prefix; find its headers
# directly (texkit uses OCIO through OpenImageIO's module).
find_path(OCIO_INCLUDE_DIR OpenColorIO/OpenColorIO.h REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED) # the glTF pass's JSON
# texfilter's exact filter: CGAL's exact polygon intersection (with GMP).
find_package(CGAL CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(PNG REQUIRED)
find_package(JPEG REQUIRED)
find_package(TIFF REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(DEFLATE REQUIRED IMPORTED_TARGET libdeflate)
# KTX2 zstd supercompression (--zstd), written and read.
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
# The GPU block encoder besides texkit's own: ASTC (Arm's astcenc).
find_package(astcenc CONFIG REQUIRED)

# Debian's OpenImageIO config lists include folders of optional packages
# (OpenCV) that need not be installed; keep only the folders that exist.
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
set(_oiio_keep "")
foreach(_d IN LISTS _oiio_inc)
  if(EXISTS "${_d}")
    list(APPEND _oiio_keep "${_d}")
  endif()
endforeach()
set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_keep}")

include(GNUInstallDirs)
include(cmake/texkit_tool.cmake)

add_subdirectory(lib)
add_subdirectory(tools)
add_subdirectory(bench)

if(TEXKIT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TEXKIT_FUZZ)
  enable_testing()
  add_subdirectory(tests/fuzz)
endif()
