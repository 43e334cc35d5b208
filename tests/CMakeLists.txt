find_package(GTest REQUIRED)
include(GoogleTest)

# One executable per tier; ctest sees every test case (gtest_discover_tests) under a label of its tier.
function(poresift_test_tier tier)
  add_executable(test_${tier} ${ARGN})
  target_link_libraries(test_${tier} PRIVATE poresift::poresift poresift::io GTest::gtest_main poresift_warnings)
  target_include_directories(test_${tier} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(test_${tier} TEST_PREFIX "${tier}." PROPERTIES LABELS ${tier} DISCOVERY_TIMEOUT 60)
endfunction()

poresift_test_tier(unit
  unit/test_ls_growth.cpp
  unit/test_contacts.cpp
  unit/test_hertz.cpp
  unit/test_contact_laws.cpp
  unit/test_dem_neighbor_list.cpp
  unit/test_dem_simulation.cpp
  unit/test_dem_timestep.cpp
  unit/test_triad.cpp
  unit/test_csv.cpp
  unit/test_io_bed_csv.cpp
  unit/test_io_lammps.cpp
  unit/test_io_vtk.cpp
  unit/test_scene_toml.cpp
  unit/test_threshold_tables.cpp
  unit/test_reproduce_output.cpp
  unit/test_report.cpp
  unit/test_percolation_output.cpp
  unit/test_io_dem_state.cpp
  unit/test_size_distribution.cpp
  unit/test_bed_protocol.cpp
  unit/test_bed_config.cpp
  unit/test_percolation.cpp
  unit/test_paper_plan.cpp
  unit/test_library_runs.cpp
)
# Test data lives in the repository (tests/data; the LIGGGHTS bed and decks in tests/data/liggghts,
# with how to regenerate them): a plain clone runs every test.
target_compile_definitions(test_unit PRIVATE PORESIFT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data"
                                             PORESIFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(test_unit PRIVATE nlohmann_json::nlohmann_json)  # test_library_runs.cpp edits a checkpoint.json
poresift_test_tier(property
  property/test_cell_list.cpp
  property/test_dem_conservation.cpp
  property/test_dem_isa.cpp
  property/test_triad_invariants.cpp
  property/test_triad_reference.cpp
  property/test_facet_constriction.cpp
  property/test_throats_invariants.cpp
)
target_link_libraries(test_property PRIVATE quadmath)
poresift_test_tier(validation
  validation/test_ls_jamming.cpp
  validation/test_bed_statistics.cpp
  validation/test_descartes.cpp
  validation/test_contact_single.cpp
  validation/test_hooke_viscous.cpp
  validation/test_dem_benchmarks.cpp
  validation/test_dem_groove.cpp
  validation/test_dem_servo.cpp
  validation/test_paper_closed_forms.cpp
  validation/test_percolation_vs_dem.cpp
  validation/test_percolation_regimes.cpp
  validation/test_percolation_materials.cpp
  validation/test_throats_crystals.cpp
  validation/test_tessellation_slabs.cpp
  validation/test_size_distribution_paper.cpp
  validation/test_bed_generation.cpp
)
# The fines engine against dem::Simulation, and the two regimes, on the LIGGGHTS bed
# (tests/data/liggghts/bed.data: test_percolation_vs_dem.cpp, test_percolation_regimes.cpp).
target_compile_definitions(test_validation PRIVATE PORESIFT_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
target_compile_definitions(test_validation PRIVATE PORESIFT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")  # the recipes in studies/beds
# The throats against an independent numpy/scipy implementation (Debian's python3-scipy).
if(PORESIFT_BUILD_APPS)
  add_test(NAME validation.throats_vs_scipy
           COMMAND ${PORESIFT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/validation/cross_check_throats.py $<TARGET_FILE:poresift>)
  set_tests_properties(validation.throats_vs_scipy PROPERTIES LABELS validation TIMEOUT 120)
endif()

# No include cycle between the domain folders, and every include points down the layers
# (tests/layout/check_include_layers.py holds the order; docs/ARCHITECTURE.md, "Layers").
add_test(NAME unit.include_layers
         COMMAND ${PORESIFT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/layout/check_include_layers.py ${PROJECT_SOURCE_DIR})
set_tests_properties(unit.include_layers PROPERTIES LABELS unit)

# The command line's machine-readable contract, driven from Python's standard library only.
if(PORESIFT_BUILD_APPS)
  add_test(NAME cli.contract
           COMMAND ${PORESIFT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_cli.py $<TARGET_FILE:poresift>)
  set_tests_properties(cli.contract PROPERTIES LABELS cli)
endif()
# `poresift reproduce --quick`: the whole paper at reduced size, interrupted, resumed, cached.
if(PORESIFT_BUILD_APPS)
  add_test(NAME cli.reproduce
           COMMAND ${PORESIFT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_reproduce_cli.py $<TARGET_FILE:poresift>)
  set_tests_properties(cli.reproduce PROPERTIES LABELS cli TIMEOUT 900)
endif()
# Under mpirun: percolate spread over ranks bit for bit, stop and resume across rank counts,
# refusals, reproduce --quick over 2 ranks (tests/cli/test_mpi_cli.py).
if(PORESIFT_BUILD_APPS AND PORESIFT_WITH_MPI)
  add_test(NAME cli.mpi
           COMMAND ${PORESIFT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_mpi_cli.py $<TARGET_FILE:poresift> ${PORESIFT_MPIEXEC})
  set_tests_properties(cli.mpi PROPERTIES LABELS cli TIMEOUT 1500)
endif()
# poresift percolate's contract, interruption and resumption, bad input.
if(PORESIFT_BUILD_APPS)
  add_test(NAME cli.percolate
           COMMAND ${PORESIFT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_percolate_cli.py $<TARGET_FILE:poresift>)
  set_tests_properties(cli.percolate PROPERTIES LABELS cli TIMEOUT 300)
endif()

# `poresift bed`: recipes, JSON keys, --particles, seeds, interrupt and resume (tests/cli/test_bed_cli.py).
if(PORESIFT_BUILD_APPS)
  add_test(NAME cli.bed
           COMMAND ${PORESIFT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_bed_cli.py $<TARGET_FILE:poresift>
                   ${PROJECT_SOURCE_DIR}/studies/beds)
  set_tests_properties(cli.bed PROPERTIES LABELS cli TIMEOUT 300)
endif()

# `poresift bed --export-lammps`: the deck run by LAMMPS (lmp, scripts/install-deps.sh) builds the bed
# poresift builds, within the seed-to-seed scatter (tests/cli/test_bed_lammps_cli.py).
if(PORESIFT_BUILD_APPS)
  add_test(NAME cli.bed_lammps
           COMMAND ${PORESIFT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_bed_lammps_cli.py $<TARGET_FILE:poresift>
                   ${CMAKE_CURRENT_SOURCE_DIR}/data/lammps ${PROJECT_SOURCE_DIR}/studies/beds)
  set_tests_properties(cli.bed_lammps PROPERTIES LABELS cli TIMEOUT 600)
endif()

# The golden set: every command's JSON and files on small inputs, byte for byte (tests/regression/README.md).
if(PORESIFT_BUILD_APPS)
  add_test(NAME regression.golden
           COMMAND ${PORESIFT_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/regression/golden.py $<TARGET_FILE:poresift> check)
  set_tests_properties(regression.golden PROPERTIES LABELS regression TIMEOUT 900)
endif()

# The installed CMake package: the build tree's libraries, headers and package installed into
# tests/consumer/ of the build folder, the project tests/consumer (find_package(poresift),
# poresift::poresift, poresift::io) configured, built and run against it (tests/consumer/run.cmake).
add_test(NAME package.consumer
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
                 -DCONSUMER_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -DBED=${CMAKE_CURRENT_SOURCE_DIR}/data/liggghts/bed.dump
                 -DGENERATOR=${CMAKE_GENERATOR} -DMAKE_PROGRAM=${CMAKE_MAKE_PROGRAM}
                 -DCXX_COMPILER=${CMAKE_CXX_COMPILER} "-DCXX_FLAGS=${CMAKE_CXX_FLAGS}"
                 "-DCXX_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}" -DBUILD_TYPE=${CMAKE_BUILD_TYPE}
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run.cmake)
set_tests_properties(package.consumer PROPERTIES LABELS package TIMEOUT 300)
