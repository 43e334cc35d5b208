# ctest python.install: installs the python component of BUILD into PREFIX and imports poresift from
# PREFIX/SITE with Debian's interpreter, checking that it is that copy and that it works.
file(REMOVE_RECURSE ${PREFIX})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD} --component python --prefix ${PREFIX}
                RESULT_VARIABLE rc OUTPUT_QUIET)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "cmake --install --component python failed (${rc})")
endif()
if(IS_ABSOLUTE ${SITE})
  message(FATAL_ERROR "PORESIFT_PYTHON_INSTALL_DIR is absolute (${SITE}, a virtual environment's): this test installs under a prefix")
endif()
set(ENV{PYTHONPATH} ${PREFIX}/${SITE})
execute_process(COMMAND ${PYTHON} -c
  "import sys, poresift; assert poresift.__file__.startswith(sys.argv[1]), poresift.__file__; print(poresift.threshold_w(0.2)); assert (poresift._DATA / 'plots' / 'percolation.py').exists() and (poresift._DATA / 'studies' / 'paper.toml').exists()"
  ${PREFIX} WORKING_DIRECTORY ${PREFIX} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out MATCHES "^8\\.0801")
  message(FATAL_ERROR "the installed poresift did not import and work: ${out} ${err}")
endif()
message(STATUS "installed poresift imports from ${PREFIX}/${SITE}: threshold_w(0.2) = ${out}")
