# The texkit library: OpenEXR, libpng, libdeflate (EXR ZIP chunks, src/exr_chunk.h) and CGAL directly; OpenImageIO (other formats, OCIO)
# only through the module built below, loaded on first use (src/plugin.h).
file(GLOB TEXKIT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(texkit STATIC ${TEXKIT_SOURCES})
target_include_directories(texkit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Version macros only (oiioversion.h, OpenColorABI.h): nothing is linked.
target_include_directories(texkit PRIVATE ${OCIO_INCLUDE_DIR})
target_compile_definitions(texkit PRIVATE TEXKIT_VERSION="${PROJECT_VERSION}")
target_compile_options(texkit PRIVATE -Wall -Wextra)
target_link_libraries(texkit
  PUBLIC CLI11::CLI11 Threads::Threads ${CMAKE_DL_LIBS}
  PRIVATE OpenEXR::OpenEXR OpenEXR::OpenEXRCore CGAL::CGAL PNG::PNG PkgConfig::DEFLATE)

# lib/texkit/libtexkit-oiio.so beside bin/, in the build and install trees.
add_library(texkit-oiio MODULE ${CMAKE_CURRENT_SOURCE_DIR}/plugin/oiio_backend.cpp)
target_include_directories(texkit-oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(texkit-oiio PRIVATE -Wall -Wextra)
target_link_libraries(texkit-oiio PRIVATE OpenImageIO::OpenImageIO
                      OpenImageIO::OpenImageIO_Util)
# It must need nothing from the tools: every symbol resolved at link time.
target_link_options(texkit-oiio PRIVATE -Wl,--no-undefined)
set_target_properties(texkit-oiio PROPERTIES
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/texkit)
install(TARGETS texkit-oiio LIBRARY DESTINATION lib/texkit)
