add_library(lbdem_kernels STATIC exec.cpp stream_collide.cpp halo.cpp walls.cpp moments.cpp
            particle_map.cpp particle_bb.cpp particle_change.cpp)
target_include_directories(lbdem_kernels PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(lbdem_kernels PUBLIC lbdem_flags)
