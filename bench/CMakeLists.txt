add_executable(lbdem-bench bench_fluid.cpp)
target_link_libraries(lbdem-bench PRIVATE lbdem_core benchmark::benchmark)
add_executable(lbdem-bench-coupling bench_coupling.cpp)
target_link_libraries(lbdem-bench-coupling PRIVATE lbdem_core benchmark::benchmark)
