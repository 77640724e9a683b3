# Microbenchmarks (run by hand; see bench/*.sh for the side-by-side ones).
add_executable(texkit_bench_sat sat_micro.cpp)
target_link_libraries(texkit_bench_sat PRIVATE texkit_algo)
add_executable(texkit_bench_ggx ggx_micro.cpp)
target_link_libraries(texkit_bench_ggx PRIVATE texkit_algo texkit_io)
add_executable(texkit_bench_big big_texture.cpp)
target_link_libraries(texkit_bench_big PRIVATE texkit_io)
