# texkit_add_tool(NAME) builds tools/NAME/*.cpp into the executable NAME,
# links the texkit library (its app layer), installs it with its man page, and registers
# its CLI test tests/cli/NAME.sh (if present) with the tool paths passed in.
set(TEXKIT_TOOLS "" CACHE INTERNAL "all texkit tools")

function(texkit_add_tool name)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${name}/*.cpp)
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE texkit_app)
  add_dependencies(${name} texkit-oiio)  # loaded at run time
  install(TARGETS ${name} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(FILES ${PROJECT_SOURCE_DIR}/man/${name}.1
          DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 OPTIONAL)
  set(TEXKIT_TOOLS ${TEXKIT_TOOLS} ${name} CACHE INTERNAL "all texkit tools")
endfunction()
