add_library(lbdem_kernels STATIC exec.cpp stream_collide.cpp halo.cpp walls.cpp moments.cpp
            particle_map.cpp particle_bb.cpp particle_change.cpp)
target_include_directories(lbdem_kernels PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(lbdem_kernels PUBLIC lbdem_flags)
# The mapping's candidate loop takes square roots of non-negative values only; without
# the errno path (a call that stops the vectoriser) it runs as vectors. sqrt is
# exact either way, so the map has the same bits.
set_source_files_properties(particle_map.cpp PROPERTIES COMPILE_OPTIONS -fno-math-errno)
