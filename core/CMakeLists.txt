add_custom_target(lbdem_build_info ALL
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/build_info.cpp
          "-DFLAGS=${CMAKE_BUILD_TYPE} ${CMAKE_CXX_FLAGS}"
          -P ${CMAKE_SOURCE_DIR}/cmake/build_info.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/build_info.cpp)
add_library(lbdem_core STATIC fluid.cpp particles.cpp dem.cpp packing.cpp suspension.cpp rheology.cpp checkpoint.cpp sweep.cpp io_xdmf.cpp particle_mapper.cpp coupling.cpp scene_reader.cpp scene.cpp io_hdf5.cpp channel_run.cpp stop.cpp
            ${CMAKE_BINARY_DIR}/build_info.cpp)
add_dependencies(lbdem_core lbdem_build_info)
target_include_directories(lbdem_core PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(lbdem_core PUBLIC lbdem_kernels Eigen3::Eigen ${HDF5_C_LIBRARIES} fmt::fmt
                      tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json)
# Eigen reaches GCC 12's false AVX-512 warning here (top-level CMakeLists.txt).
set_source_files_properties(packing.cpp sweep.cpp channel_run.cpp PROPERTIES COMPILE_OPTIONS "${LBDEM_EIGEN_AVX512_NO_FALSE_WARNING}")
