add_executable(lbdem-bench bench_fluid.cpp)
target_link_libraries(lbdem-bench PRIVATE lbdem_core benchmark::benchmark)
