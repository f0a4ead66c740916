add_library(lbdem_core STATIC fluid.cpp)
target_link_libraries(lbdem_core PUBLIC lbdem_kernels)
