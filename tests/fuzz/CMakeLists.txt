# The libFuzzer target and its smoke run (label: fuzz): a minute-scale run
# from a seed corpus made on the fly, which must end without a finding.
add_executable(texkit_fuzz ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_texkit.cpp)
# The I/O layer's private headers: the fuzzer calls its header checks directly.
target_include_directories(texkit_fuzz PRIVATE ${PROJECT_SOURCE_DIR}/lib/io/src)
target_link_libraries(texkit_fuzz PRIVATE texkit_app OpenEXR::OpenEXR)
target_link_options(texkit_fuzz PRIVATE -fsanitize=fuzzer)
add_test(NAME fuzz.smoke
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/smoke.sh $<TARGET_FILE:texkit_fuzz>
          ${PROJECT_SOURCE_DIR})
set_tests_properties(fuzz.smoke PROPERTIES LABELS fuzz TIMEOUT 600)
