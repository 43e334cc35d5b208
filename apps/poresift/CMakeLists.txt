find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(fmt REQUIRED)

add_executable(poresift
  main.cpp
  cli_support.cpp
  cmd_threshold.cpp
  cmd_throat.cpp
  cmd_figure.cpp
  cmd_throats.cpp
  cmd_dem.cpp
  cmd_percolate.cpp
  cmd_reproduce.cpp
  cmd_bed.cpp
  plotting.cpp
)
target_link_libraries(poresift PRIVATE poresift::poresift poresift::io poresift::reproduce CLI11::CLI11 nlohmann_json::nlohmann_json
                                       fmt::fmt poresift_warnings)
target_compile_definitions(poresift PRIVATE
  PORESIFT_VERSION="${PROJECT_VERSION}"
  PORESIFT_PYTHON="${PORESIFT_PYTHON}"
  PORESIFT_PLOT_DIR_SOURCE="${PROJECT_SOURCE_DIR}/plots"
  PORESIFT_PLOT_DIR_INSTALL="${CMAKE_INSTALL_FULL_DATADIR}/poresift/plots"
  PORESIFT_STUDIES_DIR_SOURCE="${PROJECT_SOURCE_DIR}/studies")
if(PORESIFT_WITH_MPI)
  target_link_libraries(poresift PRIVATE poresift::mpi)
  target_compile_definitions(poresift PRIVATE PORESIFT_WITH_MPI=1)
endif()
install(TARGETS poresift RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/plots/ DESTINATION ${CMAKE_INSTALL_DATADIR}/poresift/plots
        FILES_MATCHING PATTERN "*.py")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/studies/ DESTINATION ${CMAKE_INSTALL_DATADIR}/poresift/studies
        FILES_MATCHING PATTERN "*.toml")
