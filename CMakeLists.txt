cmake_minimum_required(VERSION 3.16)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  # Paths relative to the source folder make the cache hit for any clone of the repository;
  # with -g (deal.II's flags) ccache would also hash the build folder, unless told not to.
  set(CMAKE_CXX_COMPILER_LAUNCHER
      "${CMAKE_COMMAND};-E;env;CCACHE_BASEDIR=${CMAKE_SOURCE_DIR};CCACHE_NOHASHDIR=1;${CCACHE_PROGRAM}")
endif()

find_package(deal.II 9.4 REQUIRED HINTS ${DEAL_II_DIR} $ENV{DEAL_II_DIR})
# deal.II's own build-type switch would otherwise pick Debug when both variants exist.
set(DEAL_II_BUILD_TYPE "Release")
deal_ii_initialize_cached_variables()

project(heart_cosimulator LANGUAGES C CXX)
# deal.II empties the build-type flags and hands its own to the targets it sets up; the
# targets without deal.II (coupling_lib, the ionic models) need their own.
set(CMAKE_CXX_FLAGS_RELEASE "-O2 -DNDEBUG")
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

foreach(feature MPI PETSC METIS HDF5)
  if(NOT DEAL_II_WITH_${feature})
    message(FATAL_ERROR "deal.II at ${deal.II_DIR} was built without ${feature}; the heart co-simulator needs it.")
  endif()
endforeach()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)

add_compile_options(-Wall -Wextra)

add_subdirectory(coupling_lib)
add_subdirectory(common)
add_subdirectory(circulation_solver)
add_subdirectory(ep_solver)
add_subdirectory(preprocess)
add_subdirectory(mechanics_fsi_solver)
add_subdirectory(ale_solver)

enable_testing()
add_subdirectory(tests)
