# The texkit library, in four layers, each a target that depends only on
# the ones below it (lib/README.md has the map):
#   core  images, errors, the thread pool, progress, wrap and sampling, names
#   algo  the algorithms: pyramid, sat, normal maps, environments, irradiance,
#         texture filters (CGAL for the exact one); Images in, Images out
#   io    files: EXR through OpenEXR (libdeflate for ZIP chunks), PNG through
#         libpng, JPEG through libjpeg, TIFF read through libtiff, Targa
#         read and tiled TIFF written by texkit (libdeflate), KTX2, KTX 1
#         and DDS (GPU blocks by texkit's encoders,
#         and astcenc, the formats' packing in algo), the rest
#         and OpenColorIO through
#         OpenImageIO's module
#   app   the command line and one run per tool: options -> read -> algorithm
#         -> write
function(texkit_layer name)
  file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/src/*.cpp)
  # (io's OpenImageIO backend is a module of its own, below.)
  list(FILTER sources EXCLUDE REGEX "/io/src/oiio/backend\\.cpp$")
  add_library(texkit_${name} STATIC ${sources})
  target_include_directories(texkit_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/${name}/include
                             PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/${name}/src)
  target_compile_options(texkit_${name} PRIVATE -Wall -Wextra)
endfunction()

texkit_layer(core)
target_compile_definitions(texkit_core PRIVATE TEXKIT_VERSION="${PROJECT_VERSION}")
target_link_libraries(texkit_core PUBLIC Threads::Threads)

# The algorithms, one static library per family (lib/README.md), each
# linking only the families it may use, so that the linker keeps their
# dependencies one way as it keeps the layers': core <- {mip, bump, env, gpu},
# mip <- filter, env <- ibl, {filter, env} <- render.
# texkit_algo is all of them.
function(texkit_family name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/algo/src/${name}/*.cpp)
  add_library(texkit_${name} STATIC ${sources})
  target_include_directories(texkit_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/algo/include
                             PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/algo/src/${name})
  target_compile_options(texkit_${name} PRIVATE -Wall -Wextra)
  target_link_libraries(texkit_${name} PUBLIC texkit_core ${ARGN})
  # Every symbol of the family resolved by itself and the families it
  # names (a program of the whole archive links, or the build fails).
  add_executable(texkit_${name}_links ${CMAKE_CURRENT_SOURCE_DIR}/algo/links.cpp)
  target_link_libraries(texkit_${name}_links PRIVATE
    -Wl,--whole-archive texkit_${name} -Wl,--no-whole-archive)
  set_target_properties(texkit_${name}_links PROPERTIES RUNTIME_OUTPUT_DIRECTORY
                        ${CMAKE_BINARY_DIR}/links)
endfunction()
texkit_family(mip)
texkit_family(bump)
texkit_family(filter texkit_mip CGAL::CGAL)
texkit_family(env)
texkit_family(ibl texkit_env)
texkit_family(gpu)
texkit_family(render texkit_filter texkit_env)
add_library(texkit_algo INTERFACE)
target_link_libraries(texkit_algo INTERFACE texkit_mip texkit_bump texkit_filter texkit_env
                      texkit_ibl texkit_gpu texkit_render)

texkit_layer(io)
target_link_libraries(texkit_io PUBLIC texkit_core texkit_gpu ${CMAKE_DL_LIBS}
  PRIVATE OpenEXR::OpenEXR OpenEXR::OpenEXRCore PNG::PNG JPEG::JPEG TIFF::TIFF PkgConfig::DEFLATE PkgConfig::ZSTD
  astcenc::astcenc)

texkit_layer(app)
# Version macros only (oiioversion.h, OpenColorABI.h) for --version: nothing
# of OpenImageIO or OpenColorIO is linked.
target_include_directories(texkit_app PRIVATE ${OCIO_INCLUDE_DIR})
target_link_libraries(texkit_app PUBLIC texkit_algo texkit_io CLI11::CLI11
  PRIVATE OpenEXR::OpenEXR nlohmann_json::nlohmann_json)

# lib/texkit/libtexkit-oiio.so beside bin/, in the build and install trees.
add_library(texkit-oiio MODULE ${CMAKE_CURRENT_SOURCE_DIR}/io/src/oiio/backend.cpp)
target_include_directories(texkit-oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/core/include
                           ${CMAKE_CURRENT_SOURCE_DIR}/io/include ${CMAKE_CURRENT_SOURCE_DIR}/io/src)
target_compile_options(texkit-oiio PRIVATE -Wall -Wextra)
# OpenColorIO itself only to ask whether a colour space is data (isdata),
# which OIIO's ColorConfig does not say.
find_library(OCIO_LIBRARY OpenColorIO REQUIRED)
target_include_directories(texkit-oiio PRIVATE ${OCIO_INCLUDE_DIR})
target_link_libraries(texkit-oiio PRIVATE OpenImageIO::OpenImageIO
                      OpenImageIO::OpenImageIO_Util ${OCIO_LIBRARY})
# It must need nothing from the tools: every symbol resolved at link time.
target_link_options(texkit-oiio PRIVATE -Wl,--no-undefined)
set_target_properties(texkit-oiio PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/texkit)
install(TARGETS texkit-oiio LIBRARY DESTINATION lib/texkit)
