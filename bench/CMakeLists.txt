find_package(benchmark REQUIRED)

# The LIGGGHTS bed and decks the benchmarks run on: the repository's test data by default, so that a
# plain clone runs them; point it elsewhere (another LIGGGHTS run of tests/data/liggghts/regen.sh)
# with -DPORESIFT_BENCH_DATA_DIR=DIR. bench_throats and bench_percolate also take --bed PATH.
set(PORESIFT_BENCH_DATA_DIR "${PROJECT_SOURCE_DIR}/tests/data/liggghts" CACHE PATH
    "Folder with bed.data, bed.dump and fines_init_R{6,7}_np1.dump for the benchmarks")

# Every benchmark prints one line of JSON (bench/one_line_json.hpp) and, with --table, Google
# Benchmark's usual console table.
function(poresift_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE poresift::poresift benchmark::benchmark poresift_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endfunction()

poresift_benchmark(bench_triad bench_triad.cpp)

# The throat analysis end to end (reads a bed file, so poresift::io) against CGAL's own
# triangulation time (the floor, so CGAL, as the core links it).
poresift_benchmark(bench_throats bench_throats.cpp)
target_link_libraries(bench_throats PRIVATE poresift::io CGAL::CGAL)
target_compile_definitions(bench_throats PRIVATE PORESIFT_BENCH_DATA_DIR="${PORESIFT_BENCH_DATA_DIR}")

# DEM settling of the LIGGGHTS bed deck, 1 and 2 threads (bench/run_liggghts_settle.sh is the peer).
poresift_benchmark(bench_dem_settle bench_dem_settle.cpp)
target_link_libraries(bench_dem_settle PRIVATE poresift::io)
target_compile_definitions(bench_dem_settle PRIVATE PORESIFT_BENCH_DATA_DIR="${PORESIFT_BENCH_DATA_DIR}")

# Lubachevsky–Stillinger growth of the paper's 10^4-sphere bed to jamming (walls in z, and periodic).
poresift_benchmark(bench_ls_growth bench_ls_growth.cpp)

# The fines engine on the LIGGGHTS percolation deck, 1 and 2 threads (bench/run_liggghts_percolate.sh is the peer).
poresift_benchmark(bench_percolate bench_percolate.cpp)
target_link_libraries(bench_percolate PRIVATE poresift::io)
target_compile_definitions(bench_percolate PRIVATE PORESIFT_BENCH_DATA_DIR="${PORESIFT_BENCH_DATA_DIR}")

# Packed-bed generation end to end: the paper's settled and compressed beds, and the LIGGGHTS peer
# deck's problem (bench/run_liggghts_bed.sh runs LIGGGHTS on it).
poresift_benchmark(bench_bed bench_bed.cpp)
