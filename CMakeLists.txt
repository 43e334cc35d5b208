cmake_minimum_required(VERSION 3.25)
project(poresift VERSION 0.1.0 DESCRIPTION "Which fines pass a packed bed of spheres" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
include(GNUInstallDirs)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PORESIFT_BUILD_APPS "Build the poresift command-line tool" ON)
option(PORESIFT_BUILD_TESTS "Build the test suite" ON)
option(PORESIFT_BUILD_BENCHMARKS "Build the benchmarks in bench/" ON)
option(PORESIFT_BUILD_PYTHON "Build the Python package (python/: pybind11, Debian's python3)" ON)
# MPI (Debian libopenmpi-dev, openmpi-bin): `mpirun -np N poresift percolate|reproduce` spread over
# processes (src/mpi). The README's build installs Open MPI; OFF builds and runs in one process.
option(PORESIFT_WITH_MPI "Build the MPI front end (mpirun poresift percolate|reproduce)" ON)
if(PORESIFT_BUILD_PYTHON)
  # The libraries go into the Python extension module, a shared object, as well as into the CLI.
  # No semantic interposition: a PIC library's own functions stay inlinable and called directly,
  # so the engines' code is what it is without PIC (bench/README, "Python package").
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
  set(PORESIFT_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python)
endif()

# Figures are drawn by matplotlib from CSV that the C++ writes. Debian's interpreter carries
# python3-matplotlib; another python3 earlier on PATH may not, so /usr/bin is searched first.
find_program(PORESIFT_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(PORESIFT_PYTHON NAMES python3)

add_library(poresift_warnings INTERFACE)
target_compile_options(poresift_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                                                   -Wno-sign-conversion)

# ---- the library core: physics and geometry only, no CLI, no file formats ----
add_library(poresift_core
  src/geometry/triad.cpp src/geometry/facet_constriction.cpp src/geometry/thresholds.cpp
  src/contact/hertz_thresholds.cpp
  src/bed/bed.cpp
  src/bed/cell_list.cpp
  src/bed/contacts.cpp
  src/bed/statistics.cpp
  src/bed/size_distribution.cpp
  src/dem/particles.cpp
  src/dem/walls.cpp
  src/dem/neighbor_list.cpp
  src/dem/timestep.cpp
  src/dem/simulation.cpp
  src/percolation/bed_index.cpp src/percolation/fines_engine.cpp src/percolation/statistics.cpp src/percolation/run.cpp
  src/packing/ls_growth.cpp
  src/packing/lattice_release.cpp
  src/packing/insertion.cpp
  src/packing/equilibrium.cpp
  src/packing/fire.cpp
  src/packing/protocol.cpp
  src/packing/stage_runner.cpp
  src/packing/settling.cpp
  src/packing/compression.cpp
  src/packing/bed_recipe.cpp
  src/study/bed_recipe_run.cpp
  src/packing/scene_particles.cpp
  src/packing/scene_run.cpp
  src/throats/tessellation.cpp src/throats/analysis.cpp src/throats/passing.cpp
  src/study/threshold_curves.cpp
  src/study/threshold_tables.cpp
  src/study/paper_closed_forms.cpp
  src/study/throat_study.cpp
  src/study/paper_plan.cpp
)
add_library(poresift::poresift ALIAS poresift_core)
set_target_properties(poresift_core PROPERTIES OUTPUT_NAME poresift EXPORT_NAME poresift)
target_include_directories(poresift_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(poresift_core PUBLIC cxx_std_20)
# CGAL (header-only since 5.0) for the tessellations; GMP and MPFR come with its exact kernels.
find_package(CGAL REQUIRED)
# OpenMP for the DEM force loop (src/dem); PUBLIC so that tests can set the thread count.
find_package(OpenMP REQUIRED)
target_link_libraries(poresift_core PUBLIC OpenMP::OpenMP_CXX)
# fmt (Debian libfmt-dev) formats the reproduce plan's messages (src/study/paper_plan.cpp).
find_package(fmt REQUIRED)
target_link_libraries(poresift_core PRIVATE poresift_warnings CGAL::CGAL fmt::fmt)
# TBB (Debian libtbb-dev) for CGAL's parallel triangulation of large beds (throats/tessellation);
# optional: without it the tessellation runs on one thread, with the same results.
option(PORESIFT_WITH_TBB "Parallel tessellation with TBB, where found" ON)
set(PORESIFT_HAS_TBB OFF)
if(PORESIFT_WITH_TBB)
  find_package(TBB QUIET)
  if(TBB_FOUND)
    set(PORESIFT_HAS_TBB ON)
    # What CGAL::TBB_support carries, on targets that the package config can find again.
    target_compile_definitions(poresift_core PRIVATE CGAL_LINKED_WITH_TBB NOMINMAX)
    target_link_libraries(poresift_core PRIVATE TBB::tbb TBB::tbbmalloc)
  else()
    message(STATUS "poresift: TBB not found, the tessellation runs on one thread")
  endif()
endif()
# sqrt without errno: the contact kernels take several square roots per contact, and with errno
# each carries a test and a call path that also blocks vectorisation. poresift never reads errno.
target_compile_options(poresift_core PRIVATE -fno-math-errno)
# The DEM contact batch (simulation.cpp) is vectorised with blends that evaluate both sides of a
# choice, such as a division that is then discarded; the compiler may do that only if floating-
# point exceptions are not observed (poresift never reads the FP status flags).
# It does not use CGAL, so it also drops CGAL's -frounding-math, under which sqrt is not a pure
# function and no loop that takes one is vectorised.
# And it must not contract a*b + c into an FMA, which GCC does even in ISO C++ mode wherever the
# target has FMA: that would round differently from the baseline variant (simd/isa.hpp: one per
# instruction set), and the same input would give other bits on another processor
# (tests/unit: VectorisedContactBatchGivesTheScalarLawsBits; tests/property: DemIsa).
set_source_files_properties(src/dem/simulation.cpp PROPERTIES COMPILE_OPTIONS
                            "-fno-trapping-math;-fno-rounding-math;-ffp-contract=off")
# The fines engine (src/percolation/fines_engine.cpp) vectorises the same contact law, for the same reasons,
# and must not contract a*b+c into FMA: GCC does so in C++ even with -std=c++20 wherever the target
# has FMA (its AVX2/AVX-512 variants), which changes the rounding (fines_engine.cpp).
set_source_files_properties(src/percolation/fines_engine.cpp PROPERTIES COMPILE_OPTIONS
                            "-fno-trapping-math;-fno-rounding-math;-ffp-contract=off")

# ---- readers and writers, on top of the core ----
find_package(nlohmann_json REQUIRED)
add_library(poresift_io
  src/io/csv.cpp
  src/io/input_error.cpp
  src/io/bed_csv.cpp
  src/io/lammps.cpp
  src/io/lammps_deck.cpp
  src/io/bed_file.cpp
  src/io/vtk.cpp
  src/io/throats_csv.cpp
  src/io/scene_toml.cpp
  src/io/dem_state.cpp
  src/io/scene_output.cpp
  src/io/report.cpp
  src/io/threshold_output.cpp
  src/io/reproduce_output.cpp
  src/io/study_cache.cpp
  src/io/paper_plan.cpp
  src/io/bed_config.cpp
  src/io/percolation_output.cpp
  src/io/throat_study_output.cpp
  src/io/bed_output.cpp
  src/io/flat_json.cpp
)
add_library(poresift::io ALIAS poresift_io)
set_target_properties(poresift_io PROPERTIES EXPORT_NAME io)
# toml++ (Debian libtomlplusplus-dev) for DEM scene files (src/io/scene_toml.cpp).
find_package(tomlplusplus REQUIRED)
target_link_libraries(poresift_io PUBLIC poresift_core PRIVATE fmt::fmt tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json
                                                             poresift_warnings)
target_compile_definitions(poresift_io PRIVATE PORESIFT_VERSION_STRING="${PROJECT_VERSION}")

# ---- reproduce: the paper's plan run case by case, above io (it drives the runs and io together) ----
add_library(poresift_reproduce src/reproduce/reproduce.cpp)
add_library(poresift::reproduce ALIAS poresift_reproduce)
set_target_properties(poresift_reproduce PROPERTIES EXPORT_NAME reproduce)
target_link_libraries(poresift_reproduce PUBLIC poresift_io PRIVATE fmt::fmt poresift_warnings)

# ---- mpi: run::Collective on MPI_COMM_WORLD for the front ends; the only code that includes <mpi.h> ----
if(PORESIFT_WITH_MPI)
  # The C API from C++ (the project enables no C compiler); the deprecated C++ bindings left out.
  set(MPI_CXX_SKIP_MPICXX ON)
  find_package(MPI COMPONENTS CXX)
  if(NOT MPI_CXX_FOUND)
    message(FATAL_ERROR "PORESIFT_WITH_MPI: no MPI found; install Debian's libopenmpi-dev and openmpi-bin "
                        "(scripts/install-deps.sh) or configure with -DPORESIFT_WITH_MPI=OFF")
  endif()
  find_program(PORESIFT_MPIEXEC NAMES mpirun mpiexec HINTS ${MPIEXEC_EXECUTABLE} REQUIRED)
  add_library(poresift_mpi src/mpi/mpi_collective.cpp)
  add_library(poresift::mpi ALIAS poresift_mpi)
  target_include_directories(poresift_mpi PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(poresift_mpi PUBLIC MPI::MPI_CXX PRIVATE poresift_warnings)
endif()

if(PORESIFT_BUILD_APPS)
  add_subdirectory(apps/poresift)
endif()
if(PORESIFT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PORESIFT_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(PORESIFT_BUILD_PYTHON)
  add_subdirectory(python)
endif()

# ---- install and package config, so that find_package(poresift) works ----
# Component "development": the libraries, headers and CMake package, all that a consumer project
# needs (tests/consumer installs only it: `cmake --install BUILD --component development`); the CLI,
# its plots and studies (apps/poresift) are in the default component. A plain `cmake --install`
# installs everything.
include(CMakePackageConfigHelpers)
install(TARGETS poresift_core poresift_io poresift_reproduce poresift_warnings EXPORT poresiftTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT development)
install(DIRECTORY include/poresift DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT development)
install(EXPORT poresiftTargets NAMESPACE poresift:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/poresift
        COMPONENT development)
# Which find_dependency calls the package makes (cmake/poresiftConfig.cmake.in).
get_target_property(_poresift_core_type poresift_core TYPE)
if(_poresift_core_type STREQUAL "STATIC_LIBRARY")
  set(PORESIFT_LIBRARY_KIND static)
else()
  set(PORESIFT_LIBRARY_KIND shared)
endif()
configure_package_config_file(${CMAKE_CURRENT_SOURCE_DIR}/cmake/poresiftConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/poresiftConfig.cmake INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/poresift)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/poresiftConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/poresiftConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/poresiftConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/poresift COMPONENT development)
