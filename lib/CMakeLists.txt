# The texkit library, in four layers, each a target that depends only on
# the ones below it (lib/README.md has the map):
#   core  images, errors, the thread pool, progress, wrap and sampling, names
#   algo  the algorithms: pyramid, sat, normal maps, environments, irradiance,
#         texture filters (CGAL for the exact one); Images in, Images out
#   io    files: EXR through OpenEXR (libdeflate for ZIP chunks), PNG through
#         libpng, KTX2 and DDS (GPU blocks by libsquish and astcenc, the
#         formats' packing in algo), the rest and OpenColorIO through
#         OpenImageIO's module
#   app   the command line and one run per tool: options -> read -> algorithm
#         -> write
function(texkit_layer name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/src/*.cpp)
  add_library(texkit_${name} STATIC ${sources})
  target_include_directories(texkit_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/${name}/include
                             PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/${name}/src)
  target_compile_options(texkit_${name} PRIVATE -Wall -Wextra)
endfunction()

texkit_layer(core)
target_compile_definitions(texkit_core PRIVATE TEXKIT_VERSION="${PROJECT_VERSION}")
target_link_libraries(texkit_core PUBLIC Threads::Threads)

texkit_layer(algo)
target_link_libraries(texkit_algo PUBLIC texkit_core PRIVATE CGAL::CGAL)

texkit_layer(io)
target_link_libraries(texkit_io PUBLIC texkit_core texkit_algo ${CMAKE_DL_LIBS}
  PRIVATE OpenEXR::OpenEXR OpenEXR::OpenEXRCore PNG::PNG PkgConfig::DEFLATE PkgConfig::ZSTD
  ${SQUISH_LIBRARY} astcenc::astcenc)
target_include_directories(texkit_io PRIVATE ${SQUISH_INCLUDE_DIR})

texkit_layer(app)
# Version macros only (oiioversion.h, OpenColorABI.h) for --version: nothing
# of OpenImageIO or OpenColorIO is linked.
target_include_directories(texkit_app PRIVATE ${OCIO_INCLUDE_DIR})
target_link_libraries(texkit_app PUBLIC texkit_algo texkit_io CLI11::CLI11
  PRIVATE OpenEXR::OpenEXR)

# lib/texkit/libtexkit-oiio.so beside bin/, in the build and install trees.
add_library(texkit-oiio MODULE ${CMAKE_CURRENT_SOURCE_DIR}/io/oiio/oiio_backend.cpp)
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
