# texkit_add_tool(NAME [ASSETS]) builds tools/NAME/*.cpp into the executable NAME,
# links the texkit library (its app layer), installs it with its man page, and registers
# its CLI test tests/cli/NAME.sh (if present) with the tool paths passed in.
# The image tools (TEXKIT_TOOLS) also get the image contract and the
# damaged-EXR corpus (tests/CMakeLists.txt); a tool that reads other files
# (ASSETS: gltf2ktx2 reads glTF assets) keeps its own contract tests.
set(TEXKIT_TOOLS "" CACHE INTERNAL "all texkit image tools")
set(TEXKIT_ASSET_TOOLS "" CACHE INTERNAL "texkit tools that read other files than images")

function(texkit_add_tool name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE texkit_app)
  add_dependencies(${name} texkit-oiio)  # loaded at run time
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES ${PROJECT_SOURCE_DIR}/man/${name}.1
          DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 OPTIONAL)
  if("ASSETS" IN_LIST ARGN)
    set(TEXKIT_ASSET_TOOLS ${TEXKIT_ASSET_TOOLS} ${name} CACHE INTERNAL
        "texkit tools that read other files than images")
  else()
    set(TEXKIT_TOOLS ${TEXKIT_TOOLS} ${name} CACHE INTERNAL "all texkit image tools")
  endif()
endfunction()
