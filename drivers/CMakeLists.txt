add_executable(lbdem lbdem.cpp)
target_link_libraries(lbdem PRIVATE lbdem_core CLI11::CLI11)
