cmake_minimum_required(VERSION 3.25)
project(lbdem VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(LBDEM_NATIVE "Tune for the build machine (-march=native)" ON)
option(LBDEM_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
set(LBDEM_OFFLOAD "" CACHE STRING "OpenMP offload target: empty (host only) or nvptx")

find_package(OpenMP REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

# One interface target carries every compile and link flag, so that the OpenMP
# and offload flags also reach the link line (CMake's OpenMP::OpenMP_CXX does not
# add -foffload there).
add_library(lbdem_flags INTERFACE)
target_compile_options(lbdem_flags INTERFACE -Wall -Wextra -Wno-unknown-pragmas ${OpenMP_CXX_FLAGS})
target_link_options(lbdem_flags INTERFACE ${OpenMP_CXX_FLAGS})
target_link_libraries(lbdem_flags INTERFACE ${OpenMP_CXX_LIBRARIES})
if(LBDEM_NATIVE)
  target_compile_options(lbdem_flags INTERFACE -march=native -mprefer-vector-width=512)
endif()
if(LBDEM_OFFLOAD STREQUAL "nvptx")
  set(_off -foffload=nvptx-none "-foffload-options=nvptx-none=-misa=sm_80 -lm" -fcf-protection=none -fno-stack-protector)
  target_compile_options(lbdem_flags INTERFACE ${_off})
  target_link_options(lbdem_flags INTERFACE ${_off})
  target_compile_definitions(lbdem_flags INTERFACE LBDEM_OFFLOAD=1 EIGEN_DONT_VECTORIZE)
elseif(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  # With gcc-*-offload-nvptx installed, plain -fopenmp builds need this flag.
  target_compile_options(lbdem_flags INTERFACE -foffload=disable)
  target_link_options(lbdem_flags INTERFACE -foffload=disable)
endif()
if(LBDEM_SANITIZE)
  target_compile_options(lbdem_flags INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(lbdem_flags INTERFACE -fsanitize=address,undefined)
endif()
# GCC 12's AVX-512 intrinsics raise a false -Wmaybe-uninitialized on their
# deliberately undefined operands (GCC bug 105593, fixed in GCC 13); Eigen's packet
# math reaches them in a few files, which take this option (thousands of lines of
# noise per build otherwise).
set(LBDEM_EIGEN_AVX512_NO_FALSE_WARNING "")
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  set(LBDEM_EIGEN_AVX512_NO_FALSE_WARNING -Wno-maybe-uninitialized)
endif()

execute_process(COMMAND git rev-parse --short=12 HEAD WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
                OUTPUT_VARIABLE LBDEM_GIT_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT LBDEM_GIT_COMMIT)
  set(LBDEM_GIT_COMMIT "unknown")
endif()

add_subdirectory(kernels)
add_subdirectory(core)
add_subdirectory(drivers)
add_subdirectory(bench)
enable_testing()
add_subdirectory(tests)
