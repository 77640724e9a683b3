find_package(GTest REQUIRED)
include(GoogleTest)

# Unit tests (label: unit). The algorithm tests link the core and algorithm
# layers alone: no OpenEXR, OpenImageIO or CLI11 (the layers' promise, kept
# by the linker). The rest test files, the tool runs and the command line.
file(GLOB ALGO_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/algo/*.cpp)
add_executable(texkit_algo_tests ${ALGO_TESTS})
target_include_directories(texkit_algo_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/unit)
target_link_libraries(texkit_algo_tests PRIVATE texkit_algo GTest::gtest GTest::gtest_main)
gtest_discover_tests(texkit_algo_tests
  PROPERTIES LABELS unit ENVIRONMENT "LC_ALL=C"
  DISCOVERY_TIMEOUT 60)

file(GLOB IO_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/io/*.cpp)
add_executable(texkit_unit_tests ${IO_TESTS})
# The I/O layer's private headers too: its chunk coder and header scan are
# tested directly.
target_include_directories(texkit_unit_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/unit
                           ${PROJECT_SOURCE_DIR}/lib/io/src)
# zlib: an independent decoder for texkit's ZIP chunks.
find_package(ZLIB REQUIRED)
# libsquish: the peer texkit's BC1 encoder is held against (Debian's
# libsquish.pc has an empty prefix: find the files themselves).
find_path(SQUISH_INCLUDE_DIR squish.h REQUIRED)
find_library(SQUISH_LIBRARY squish REQUIRED)
target_include_directories(texkit_unit_tests PRIVATE ${SQUISH_INCLUDE_DIR})
target_link_libraries(texkit_unit_tests PRIVATE texkit_app OpenEXR::OpenEXR
  OpenImageIO::OpenImageIO ZLIB::ZLIB ${SQUISH_LIBRARY} GTest::gtest GTest::gtest_main)
add_dependencies(texkit_unit_tests texkit-oiio)
gtest_discover_tests(texkit_unit_tests
  PROPERTIES LABELS unit ENVIRONMENT "LC_ALL=C"
  DISCOVERY_TIMEOUT 60)

# A real GPU driver's cube-map lookup (Mesa's llvmpipe through EGL,
# surfaceless): tests/gl/gl_sample.cpp, when EGL and GLES 3 are there
# (scripts/install-deps.sh installs them); the test says so when not. A
# test peer, not texkit: never built with the sanitizers.
find_path(EGL_INCLUDE EGL/egl.h)
find_path(GLES3_INCLUDE GLES3/gl3.h)
find_library(EGL_LIBRARY EGL)
find_library(GLES_LIBRARY GLESv2)
set(GL_SAMPLE "")
if(EGL_INCLUDE AND GLES3_INCLUDE AND EGL_LIBRARY AND GLES_LIBRARY)
  add_executable(texkit_gl_sample gl/gl_sample.cpp)
  target_include_directories(texkit_gl_sample PRIVATE ${EGL_INCLUDE} ${GLES3_INCLUDE})
  target_link_libraries(texkit_gl_sample PRIVATE ${EGL_LIBRARY} ${GLES_LIBRARY})
  target_compile_options(texkit_gl_sample PRIVATE -fno-sanitize=all)
  target_link_options(texkit_gl_sample PRIVATE -fno-sanitize=all)
  set(GL_SAMPLE $<TARGET_FILE:texkit_gl_sample>)
endif()

# A UASTC texture of every mode texkit's encoder writes, for Basis
# Universal's transcoder to read in the CLI tests (tests/tools/uastc_blocks.cpp).
add_executable(texkit_uastc_blocks tools/uastc_blocks.cpp)
target_include_directories(texkit_uastc_blocks PRIVATE ${PROJECT_SOURCE_DIR}/lib/io/src)
target_link_libraries(texkit_uastc_blocks PRIVATE texkit_io)

# CLI tests (label: cli): the shared contract for every tool, then each
# tool's own script. Tool paths come from CMake, never from PATH.
find_program(SHUNIT2 shunit2 REQUIRED)
set(CLI_DIR ${CMAKE_CURRENT_SOURCE_DIR}/cli)
set(CLI_ENV
  "LC_ALL=C"
  "TEXKIT_BIN=${CMAKE_RUNTIME_OUTPUT_DIRECTORY}"
  "TEXKIT_SOURCE=${PROJECT_SOURCE_DIR}"
  "SHUNIT2=${SHUNIT2}"
  "TEXKIT_GL_SAMPLE=${GL_SAMPLE}"
  "TEXKIT_UASTC_BLOCKS=$<TARGET_FILE:texkit_uastc_blocks>")
foreach(tool IN LISTS TEXKIT_TOOLS)
  add_test(NAME cli.contract.${tool} COMMAND sh ${CLI_DIR}/contract.sh ${tool})
  set_tests_properties(cli.contract.${tool} PROPERTIES LABELS cli ENVIRONMENT "${CLI_ENV}")
  if(EXISTS ${CLI_DIR}/${tool}.sh)
    add_test(NAME cli.${tool} COMMAND sh ${CLI_DIR}/${tool}.sh)
    set_tests_properties(cli.${tool} PROPERTIES LABELS cli ENVIRONMENT "${CLI_ENV}")
  endif()
endforeach()
# KTX2 and DDS from every tool, through independent readers.
add_test(NAME cli.gpu COMMAND sh ${CLI_DIR}/gpu.sh)
set_tests_properties(cli.gpu PROPERTIES LABELS cli ENVIRONMENT "${CLI_ENV}")
foreach(tool IN LISTS TEXKIT_ASSET_TOOLS)
  add_test(NAME cli.${tool} COMMAND sh ${CLI_DIR}/${tool}.sh)
  set_tests_properties(cli.${tool} PROPERTIES LABELS cli ENVIRONMENT "${CLI_ENV}")
endforeach()
add_test(NAME cli.manpages COMMAND sh ${CLI_DIR}/manpages.sh ${TEXKIT_TOOLS} ${TEXKIT_ASSET_TOOLS})
set_tests_properties(cli.manpages PROPERTIES LABELS cli ENVIRONMENT "${CLI_ENV}")
add_test(NAME cli.samples COMMAND sh ${CLI_DIR}/samples.sh)
set_tests_properties(cli.samples PROPERTIES LABELS cli ENVIRONMENT "${CLI_ENV}")
foreach(tool IN LISTS TEXKIT_TOOLS)
  add_test(NAME cli.damaged.${tool} COMMAND sh ${CLI_DIR}/damaged.sh ${tool})
  set_tests_properties(cli.damaged.${tool} PROPERTIES LABELS cli ENVIRONMENT "${CLI_ENV}")
endforeach()
