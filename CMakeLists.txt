cmake_minimum_required(VERSION 3.22)
# C is enabled only because FindHDF5 probes the HDF5 C compiler wrapper.
project(shearcell VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Discrete-element simulator for cyclically sheared frictionless grains")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
# Portable -O2 by default in place of CMake's -O3; -O3 -march=native is the
# user's choice (SHEARCELL_NATIVE=ON), and the benchmark prints the flags it ran with.
string(REPLACE "-O3" "-O2" CMAKE_CXX_FLAGS_RELEASE "${CMAKE_CXX_FLAGS_RELEASE}")
option(SHEARCELL_NATIVE "Build with -O3 -march=native (not portable)" OFF)
option(SHEARCELL_TESTS "Build the Catch2 tests" ON)
option(SHEARCELL_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer (scripts/test-sanitize)" OFF)
option(SHEARCELL_FUZZ "Build the libFuzzer targets of tests/fuzz (clang only; scripts/fuzz)" OFF)
option(SHEARCELL_LLVM_OPENMP "Run the analysis's OpenMP threads on LLVM's runtime (libomp, Debian libomp5-14) instead of GCC's libgomp (notes/performance.md)" OFF)

# ---- options and warnings, linked PRIVATE to every target of ours -----------
add_library(shearcell_options INTERFACE)
target_compile_options(shearcell_options INTERFACE
  -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual
  # errno is never read; without this every sqrt in the pair loop carries a
  # branch to the errno-setting libm call.
  -fno-math-errno
  # No fused multiply-adds the compiler chooses per loop (only -march=native
  # could): the serial and the threaded force pass must round alike.
  -ffp-contract=off)
if(SHEARCELL_NATIVE)
  target_compile_options(shearcell_options INTERFACE -O3 -march=native)
endif()
if(SHEARCELL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SHEARCELL_FUZZ needs clang (libFuzzer): CXX=clang++ cmake ...")
  endif()
  # The library instrumented for coverage; the targets link libFuzzer's main.
  set(shearcell_sanitizers -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_compile_options(shearcell_options INTERFACE ${shearcell_sanitizers})
  target_link_options(shearcell_options INTERFACE -fsanitize=address,undefined)
elseif(SHEARCELL_SANITIZE)
  # Every finding stops the test that made it (no recovery), with a stack.
  set(shearcell_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  target_compile_options(shearcell_options INTERFACE ${shearcell_sanitizers})
  target_link_options(shearcell_options INTERFACE ${shearcell_sanitizers})
endif()

# ---- dependencies: each one is linked only where it is used -----------------
# Eigen: grain state (3xN columns), small vectors, the 3x3 contact blocks.
find_package(Eigen3 3.4 REQUIRED CONFIG)
# toml++: the config file (src/io/config.cpp only).
find_package(tomlplusplus 3 REQUIRED CONFIG)
# fmt: messages and the text formats (extended XYZ, LAMMPS data).
find_package(fmt REQUIRED CONFIG)
# CLI11: the command line (src/app only).
find_package(CLI11 REQUIRED CONFIG)
# HDF5 (C API): run output (src/io/hdf5_*.cpp only).
find_package(HDF5 REQUIRED COMPONENTS C)
# SUNDIALS CVODE: the stiff bottom-wall load law (src/wall/) and the implicit
# whole-system integrator (src/integrate/implicit_integrator.cpp), which solves
# its Newton systems with SUNDIALS' KLU (SuiteSparse) interface.
find_package(SUNDIALS 6 REQUIRED CONFIG)
# voro++ 0.4.6 (Debian voro++-dev): the Voronoi tessellation of src/analysis/voronoi.cpp.
# It ships no CMake config, so an imported target is made here; its headers are
# SYSTEM (they do not build warning-free under our flags).
find_path(VORO_INCLUDE_DIR voro++.hh PATH_SUFFIXES voro++ REQUIRED)
find_library(VORO_LIBRARY NAMES voro++ REQUIRED)
add_library(voro::voro UNKNOWN IMPORTED)
set_target_properties(voro::voro PROPERTIES
  IMPORTED_LOCATION "${VORO_LIBRARY}"
  INTERFACE_INCLUDE_DIRECTORIES "${VORO_INCLUDE_DIR}")
# OpenMP: the analysis's threads (voro++ blocks, the per-grain order
# parameters). The engine's passes run on a team of our own (core/threads.hpp).
find_package(OpenMP REQUIRED COMPONENTS CXX)
# LLVM's runtime implements GCC's GOMP_* entry points too. Linked ahead of
# libgomp (which -fopenmp and SuiteSparse still bring), it serves every
# parallel region of the process; the regions and their results are the same.
if(SHEARCELL_LLVM_OPENMP)
  find_library(SHEARCELL_LIBOMP NAMES omp libomp.so.5 PATHS /usr/lib/llvm-14/lib REQUIRED)
  message(STATUS "OpenMP runtime: ${SHEARCELL_LIBOMP}")
endif()

# OpenMPI (Debian libopenmpi-dev), optional: `mpirun -n K shearcell ensemble`
# (src/app/ensemble_mpi.cpp). Without it, ensembles run serially or with --jobs.
find_package(MPI COMPONENTS CXX)

# ---- the library ------------------------------------------------------------
add_library(shearcell_lib STATIC
  src/core/grains.cpp
  src/core/derived.cpp
  src/core/auto_dt.cpp
  src/core/threads.cpp
  src/core/pass_threads.cpp
  src/core/interrupt.cpp
  src/core/packing.cpp
  src/core/scene.cpp
  src/core/engine.cpp
  src/core/contact_pass.cpp
  src/core/guards.cpp
  src/core/observables.cpp
  src/core/cell_drive.cpp
  src/core/overlap_monitor.cpp
  src/core/planes.cpp
  src/core/contact_model.cpp
  src/contact/contact_buffers.cpp
  src/contact/wide_pass.cpp
  src/contact/wide_pass512.cpp
  src/contact/wide_pass_switch.cpp
  src/cell/geometry.cpp
  src/cell/cut.cpp
  src/cell/kinematics.cpp
  src/cell/roughness.cpp
  src/wall/wall_integrator.cpp
  src/wall/cvode_bdf.cpp
  src/wall/cvode_wall.cpp
  src/wall/euler_wall.cpp
  src/neighbor/cell_list.cpp
  src/neighbor/verlet_list.cpp
  src/integrate/verlet.cpp
  src/integrate/fire.cpp
  src/analysis/spatial_grid.cpp
  src/analysis/voronoi.cpp
  src/analysis/neighbors.cpp
  src/analysis/steinhardt.cpp
  src/analysis/crystal.cpp
  src/analysis/cna.cpp
  src/analysis/distribution.cpp
  src/analysis/frame_analysis.cpp
  src/integrate/overdamped.cpp
  src/integrate/grain_system.cpp
  src/integrate/implicit_integrator.cpp
  src/integrate/contact_newton.cpp
  src/protocol/deposit.cpp
  src/protocol/cell_run.cpp
  src/protocol/cell_parts.cpp
  src/protocol/cell_columns.cpp
  src/io/config.cpp
  src/io/xyz.cpp
  src/io/lammps_data.cpp
  src/io/import.cpp
  src/io/text_file.cpp
  src/io/frame_io.cpp
  src/io/scene_setup.cpp
  src/io/hdf5_file.cpp
  src/io/hdf5_raw.cpp
  src/io/run_output.cpp
  src/io/checkpoint.cpp
  src/io/implicit_stats_io.cpp
  src/io/wall_roughness_io.cpp
  src/io/progress.cpp
  src/io/console.cpp
  src/io/safe_file.cpp
  src/io/analysis_io.cpp
  src/io/contacts_io.cpp
  src/app/run.cpp
  src/app/bench.cpp
  src/app/info.cpp
  src/app/convert.cpp
  src/app/analyze.cpp
  src/app/ensemble.cpp
)
target_include_directories(shearcell_lib PUBLIC ${PROJECT_SOURCE_DIR}/include)
target_compile_definitions(shearcell_lib PUBLIC SHEARCELL_VERSION="${PROJECT_VERSION}")
target_link_libraries(shearcell_lib
  PUBLIC $<$<BOOL:${SHEARCELL_LLVM_OPENMP}>:${SHEARCELL_LIBOMP}> Eigen3::Eigen fmt::fmt OpenMP::OpenMP_CXX
  PRIVATE shearcell_options tomlplusplus::tomlplusplus HDF5::HDF5
          # the bottom-wall load law (src/wall/cvode_wall.cpp); dense 1x1/2x2 Newton systems
          SUNDIALS::cvode_shared SUNDIALS::nvecserial_shared SUNDIALS::sunmatrixdense_shared
          SUNDIALS::sunlinsoldense_shared
          # the Voronoi tessellation (src/analysis/voronoi.cpp only)
          voro::voro
          # the implicit whole-system integrator: sparse CSR Jacobian, KLU
          SUNDIALS::sunmatrixsparse_shared SUNDIALS::sunlinsolklu_shared)
if(MPI_CXX_FOUND)
  target_sources(shearcell_lib PRIVATE src/app/ensemble_mpi.cpp)
  target_compile_definitions(shearcell_lib PRIVATE SHEARCELL_MPI)
  target_link_libraries(shearcell_lib PRIVATE MPI::MPI_CXX)
endif()
# The contact law's four-pair AVX and eight-pair AVX-512F passes
# (include/shearcell/contact/wide_pass.hpp): the two files built with -mavx and
# -mavx512f, each run only where the CPU has it, so the build stays portable
# x86-64 and gives the same bits on every CPU.
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-mavx SHEARCELL_HAS_MAVX)
check_cxx_compiler_flag(-mavx512f SHEARCELL_HAS_MAVX512F)
if(SHEARCELL_HAS_MAVX AND CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64|amd64")
  set_source_files_properties(src/contact/wide_pass.cpp PROPERTIES COMPILE_OPTIONS -mavx)
  target_compile_definitions(shearcell_lib PRIVATE SHEARCELL_WIDE_PASS)
  set(SHEARCELL_WIDE_PASS_BUILT ON)
  if(SHEARCELL_HAS_MAVX512F)
    set_source_files_properties(src/contact/wide_pass512.cpp PROPERTIES COMPILE_OPTIONS -mavx512f)
    target_compile_definitions(shearcell_lib PRIVATE SHEARCELL_WIDE_PASS512)
    set(SHEARCELL_WIDE_PASS512_BUILT ON)
  endif()
endif()
# The flags the benchmark reports.
string(TOUPPER "${CMAKE_BUILD_TYPE}" _bt)
set(_flags "${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_bt}} -fno-math-errno -ffp-contract=off -fopenmp")
if(SHEARCELL_NATIVE)
  string(APPEND _flags " -O3 -march=native")
endif()
if(SHEARCELL_LLVM_OPENMP)
  string(APPEND _flags " (libomp)")
endif()
set_source_files_properties(src/app/bench.cpp src/app/analyze.cpp PROPERTIES
  COMPILE_DEFINITIONS "SHEARCELL_BUILD_FLAGS=\"${CMAKE_BUILD_TYPE}: ${_flags}\"")

# The validation harness (validation/, `shearcell validate`): studies built on
# the library; one file per study.
add_library(shearcell_validation STATIC
  validation/json.cpp
  validation/harness.cpp
  validation/cell_fixture.cpp
  validation/study_timestep.cpp
  validation/timestep_analysis.cpp
  validation/study_stiffness.cpp
  validation/stiffness_analysis.cpp
  validation/stiffness_parts.cpp
  validation/stiffness_runs.cpp
  validation/study_energy.cpp
  validation/energy_analysis.cpp
  validation/contact_events.cpp
  validation/study_overlap.cpp
  validation/study_quasistatic.cpp
  validation/quasistatic_plots.cpp
  validation/quasistatic_runs.cpp
  validation/quasistatic_limit.cpp
  validation/study_containment.cpp
  validation/study_hardsphere.cpp
  validation/study_extreme.cpp
)
target_include_directories(shearcell_validation PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(shearcell_validation PUBLIC shearcell_lib PRIVATE shearcell_options HDF5::HDF5)

add_executable(shearcell src/app/main.cpp)
target_link_libraries(shearcell PRIVATE shearcell_validation shearcell_lib shearcell_options CLI11::CLI11)

if(SHEARCELL_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()

# libFuzzer targets (tests/fuzz/README.md; scripts/fuzz builds and runs them).
if(SHEARCELL_FUZZ)
  foreach(target config xyz lammps run_file)
    add_executable(fuzz_${target} tests/fuzz/fuzz_${target}.cpp)
    target_link_libraries(fuzz_${target} PRIVATE shearcell_lib shearcell_options HDF5::HDF5)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()

# The work-precision study of the two integrators across k (validation/,
# notes/performance.md): `implicit_study [--grains N] [--target ERR] [--quick]`.
add_executable(implicit_study validation/implicit_study.cpp)
target_link_libraries(implicit_study PRIVATE shearcell_lib shearcell_options)

# Rerun the cycles after a cell checkpoint at another k or dt, with where the
# overlaps are (notes/cell-geometry.md): `corner_branch CHECKPOINT.h5 [--cycles N]
# [--stiffness-factor F] [--dt-factor G] [--samples M] [--out FILE]`.
add_executable(corner_branch validation/corner_branch.cpp)
target_link_libraries(corner_branch PRIVATE shearcell_validation shearcell_lib shearcell_options)
