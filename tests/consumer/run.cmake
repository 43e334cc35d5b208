# The installed package end to end (ctest package.consumer), run as
#   cmake -DBUILD_DIR=... -DWORK_DIR=... -DCONSUMER_DIR=... -DBED=... [-DGENERATOR=... -DMAKE_PROGRAM=...
#         -DCXX_COMPILER=... -DCXX_FLAGS=... -DCXX_LAUNCHER=... -DBUILD_TYPE=...] -P run.cmake
# 1. installs the build tree's libraries, headers and CMake package into WORK_DIR/prefix
#    (cmake --install BUILD_DIR --component development: nothing that the libraries do not need, so
#    the CLI and the benchmarks need not be built);
# 2. configures tests/consumer against it with CMAKE_PREFIX_PATH (no package registry), checks that
#    find_package(poresift) found that prefix and not another poresift;
# 3. builds it; 4. runs it on BED. Any step that fails fails the test.
cmake_minimum_required(VERSION 3.25)
foreach(var BUILD_DIR WORK_DIR CONSUMER_DIR BED)
  if(NOT DEFINED ${var} OR "${${var}}" STREQUAL "")
    message(FATAL_ERROR "run.cmake: -D${var}=... is required")
  endif()
endforeach()

function(step what)
  message(STATUS "package.consumer: ${what}")
  execute_process(COMMAND ${ARGN} RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "package.consumer: ${what} failed (${rc})")
  endif()
endfunction()

set(prefix "${WORK_DIR}/prefix")
set(build "${WORK_DIR}/build")
file(REMOVE_RECURSE "${WORK_DIR}")
file(MAKE_DIRECTORY "${WORK_DIR}")

step("install ${BUILD_DIR} into ${prefix}"
     "${CMAKE_COMMAND}" --install "${BUILD_DIR}" --prefix "${prefix}" --component development)

set(configure "${CMAKE_COMMAND}" -S "${CONSUMER_DIR}" -B "${build}"
    "-DCMAKE_PREFIX_PATH=${prefix}" -DCMAKE_FIND_USE_PACKAGE_REGISTRY=OFF)
if(GENERATOR)
  list(APPEND configure -G "${GENERATOR}")
endif()
foreach(pair "MAKE_PROGRAM;CMAKE_MAKE_PROGRAM" "CXX_COMPILER;CMAKE_CXX_COMPILER" "CXX_FLAGS;CMAKE_CXX_FLAGS"
             "CXX_LAUNCHER;CMAKE_CXX_COMPILER_LAUNCHER" "BUILD_TYPE;CMAKE_BUILD_TYPE")
  list(GET pair 0 from)
  list(GET pair 1 to)
  if(NOT "${${from}}" STREQUAL "")
    list(APPEND configure "-D${to}=${${from}}")
  endif()
endforeach()
step("configure the consumer project" ${configure})

file(STRINGS "${build}/CMakeCache.txt" found REGEX "^poresift_DIR:")
string(REGEX REPLACE "^poresift_DIR:[A-Z]+=" "" found "${found}")
file(REAL_PATH "${found}" found_real)
file(REAL_PATH "${prefix}" prefix_real)
string(FIND "${found_real}/" "${prefix_real}/" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "package.consumer: find_package(poresift) found ${found}, not the package installed in ${prefix}")
endif()

step("build the consumer project" "${CMAKE_COMMAND}" --build "${build}")
step("run the consumer on ${BED}" "${build}/consumer" "${BED}")
message(STATUS "package.consumer: passed")
