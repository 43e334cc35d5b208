# The Python package `poresift` (python/README.md): the native module _poresift (pybind11, over the
# library's run objects) and the pure-Python front end around it (python/poresift/*.py).
#
# The package is assembled in the build tree at ${PORESIFT_PYTHON_PACKAGE_DIR}/poresift, so the
# suite imports it from there (PYTHONPATH) without installing; `cmake --install` puts the same files
# into PORESIFT_PYTHON_INSTALL_DIR (relative to the prefix: Debian's dist-packages for /usr/bin/python3).

# Debian's interpreter (it carries numpy, matplotlib, pytest): the same one the figures use.
set(Python_EXECUTABLE ${PORESIFT_PYTHON})
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

pybind11_add_module(poresift_python MODULE NO_EXTRAS
  src/module.cpp
  src/closed_forms.cpp
  src/beds.cpp
  src/throats.cpp
  src/runs.cpp
)
# NO_EXTRAS: no link-time optimisation (a serial LTO link of the whole library took minutes; the
# engines' hot loops are compiled in the libraries anyway); hidden visibility as pybind11 advises.
set_target_properties(poresift_python PROPERTIES OUTPUT_NAME _poresift CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                      LIBRARY_OUTPUT_DIRECTORY ${PORESIFT_PYTHON_PACKAGE_DIR}/poresift)
target_link_libraries(poresift_python PRIVATE poresift::poresift poresift::io poresift::reproduce fmt::fmt
                                              nlohmann_json::nlohmann_json poresift_warnings)
target_compile_definitions(poresift_python PRIVATE PORESIFT_VERSION="${PROJECT_VERSION}")

# The pure-Python files, the stubs, and the data the front end needs on a machine without the
# source tree: the plot scripts (figures) and the paper's plan (reproduce).
set(_poresift_py_files __init__.py _progress.py _poresift.pyi py.typed)
set(_poresift_py_outputs)
foreach(f IN LISTS _poresift_py_files)
  add_custom_command(OUTPUT ${PORESIFT_PYTHON_PACKAGE_DIR}/poresift/${f}
                     COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/poresift/${f}
                             ${PORESIFT_PYTHON_PACKAGE_DIR}/poresift/${f}
                     DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/poresift/${f})
  list(APPEND _poresift_py_outputs ${PORESIFT_PYTHON_PACKAGE_DIR}/poresift/${f})
endforeach()
file(GLOB _poresift_data RELATIVE ${PROJECT_SOURCE_DIR} CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/plots/*.py
     ${PROJECT_SOURCE_DIR}/studies/*.toml ${PROJECT_SOURCE_DIR}/studies/*/*.toml)
foreach(f IN LISTS _poresift_data)
  set(_to ${PORESIFT_PYTHON_PACKAGE_DIR}/poresift/data/${f})
  add_custom_command(OUTPUT ${_to} COMMAND ${CMAKE_COMMAND} -E copy_if_different ${PROJECT_SOURCE_DIR}/${f} ${_to}
                     DEPENDS ${PROJECT_SOURCE_DIR}/${f})
  list(APPEND _poresift_py_outputs ${_to})
endforeach()
add_custom_target(poresift_python_files ALL DEPENDS ${_poresift_py_outputs})
add_dependencies(poresift_python poresift_python_files)

# Where `cmake --install` puts the package: the interpreter's own place for the prefix. Debian's
# python3 reads PREFIX/lib/python3.X/dist-packages for PREFIX=/usr/local (the default prefix); a
# virtual environment's interpreter its site-packages (give -DPORESIFT_PYTHON=VENV/bin/python).
execute_process(COMMAND ${Python_EXECUTABLE} -c
  "import sys, sysconfig; v = f'python{sys.version_info[0]}.{sys.version_info[1]}'; venv = sys.prefix != sys.base_prefix; deb = 'deb_system' in sysconfig.get_scheme_names(); print(sysconfig.get_path('platlib') if venv else f'lib/{v}/' + ('dist-packages' if deb else 'site-packages'))"
  OUTPUT_VARIABLE _poresift_py_site OUTPUT_STRIP_TRAILING_WHITESPACE)
set(PORESIFT_PYTHON_INSTALL_DIR "${_poresift_py_site}" CACHE STRING
    "Where cmake --install puts the poresift Python package (relative: under the install prefix)")
install(DIRECTORY ${PORESIFT_PYTHON_PACKAGE_DIR}/poresift DESTINATION ${PORESIFT_PYTHON_INSTALL_DIR} COMPONENT python
        PATTERN "__pycache__" EXCLUDE)

# ---- tests: pytest (Debian python3-pytest) on the package in the build tree, one ctest per file ----
if(PORESIFT_BUILD_TESTS)
  set(_poresift_py_env "PYTHONPATH=${PORESIFT_PYTHON_PACKAGE_DIR}" "PORESIFT_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
                       "PORESIFT_CLI=$<TARGET_FILE:poresift>" "PYTHONDONTWRITEBYTECODE=1")
  file(GLOB _poresift_py_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(t IN LISTS _poresift_py_tests)
    get_filename_component(_name ${t} NAME_WE)
    string(REPLACE "test_" "" _name ${_name})
    add_test(NAME python.${_name} COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
             WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(python.${_name} PROPERTIES ENVIRONMENT "${_poresift_py_env}" LABELS python TIMEOUT 600)
  endforeach()
  # The installed package: `cmake --install` of the python component into a fresh prefix, imported from
  # there by Debian's python3 (not from the build tree).
  add_test(NAME python.install
           COMMAND ${CMAKE_COMMAND} -DBUILD=${CMAKE_BINARY_DIR} -DPREFIX=${CMAKE_CURRENT_BINARY_DIR}/install-test
                   -DSITE=${PORESIFT_PYTHON_INSTALL_DIR} -DPYTHON=${Python_EXECUTABLE}
                   -P ${CMAKE_CURRENT_SOURCE_DIR}/tests/install_test.cmake)
  set_tests_properties(python.install PROPERTIES LABELS python TIMEOUT 300)
endif()
if(PORESIFT_BUILD_TESTS)
  # The quick-start notebook, executed (docs/examples/quickstart.ipynb; the executed copy stays in the build).
  add_test(NAME python.notebook
           COMMAND ${Python_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tests/run_notebook.py
                   ${PROJECT_SOURCE_DIR}/docs/examples/quickstart.ipynb ${CMAKE_CURRENT_BINARY_DIR}/quickstart.executed.ipynb
           WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
  set_tests_properties(python.notebook PROPERTIES ENVIRONMENT "${_poresift_py_env}"
                       LABELS python TIMEOUT 600)
endif()
