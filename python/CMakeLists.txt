# The Python package formpursuit (docs/python.md): the extension module formpursuit._core
# (src/python/, a face over the library like src/cli/) and the pure-Python layer of
# python/formpursuit/, both laid out in ${CMAKE_BINARY_DIR}/python/formpursuit so that
# `export PYTHONPATH=$PWD/build/python` makes `import formpursuit` work, offline.

set(FORMPURSUIT_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/formpursuit)
file(GLOB FORMPURSUIT_PYTHON_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/python/*.cpp)
# NO_EXTRAS: no link-time optimisation (minutes of link time on a 2-core machine for a thin
# binding whose work is all in formpursuit_lib) and no stripping.
pybind11_add_module(formpursuit_python MODULE NO_EXTRAS ${FORMPURSUIT_PYTHON_SOURCES})
set_target_properties(formpursuit_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${FORMPURSUIT_PYTHON_DIR})
target_link_libraries(formpursuit_python PRIVATE formpursuit_lib formpursuit_options)

# _interpreter.py: the interpreter the module is built for and its package folders, where
# Debian's python3-numpy, -pandas and -matplotlib live. __init__.py adds those folders to
# sys.path when another interpreter of the same version runs it and lacks NumPy (a pyenv
# python3 first on PATH, as on this project's machines), so `python3 examples/...` works.
execute_process(COMMAND ${Python3_EXECUTABLE} -c
  "import site, sys; print(';'.join(p for p in site.getsitepackages() if p.startswith(sys.base_prefix)))"
  OUTPUT_VARIABLE FORMPURSUIT_PYTHON_SITE OUTPUT_STRIP_TRAILING_WHITESPACE)
set(site_list "")
foreach(dir IN LISTS FORMPURSUIT_PYTHON_SITE)
  string(APPEND site_list "    \"${dir}\",\n")
endforeach()
file(CONFIGURE OUTPUT ${FORMPURSUIT_PYTHON_DIR}/_interpreter.py CONTENT
"\"\"\"Written by python/CMakeLists.txt: the interpreter formpursuit._core was built for.\"\"\"
EXECUTABLE = \"${Python3_EXECUTABLE}\"
VERSION = (${Python3_VERSION_MAJOR}, ${Python3_VERSION_MINOR})
SITE_PACKAGES = [
${site_list}]
")

# The pure-Python files, copied next to the module at every build (a changed file is copied again).
file(GLOB FORMPURSUIT_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/formpursuit/*.py
     ${CMAKE_CURRENT_SOURCE_DIR}/formpursuit/py.typed)
set(copied)
foreach(file IN LISTS FORMPURSUIT_PYTHON_FILES)
  get_filename_component(name ${file} NAME)
  add_custom_command(OUTPUT ${FORMPURSUIT_PYTHON_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${file} ${FORMPURSUIT_PYTHON_DIR}/${name}
    DEPENDS ${file} VERBATIM)
  list(APPEND copied ${FORMPURSUIT_PYTHON_DIR}/${name})
endforeach()
# The MPI module next to _core (formpursuit/batch/launcher.hpp looks beside the object that holds
# the library): `mpirun -n P python3 script.py` splits montecarlo and sweep across the ranks.
if(TARGET formpursuit_mpi)
  add_custom_command(OUTPUT ${FORMPURSUIT_PYTHON_DIR}/libformpursuit_mpi.so
    COMMAND ${CMAKE_COMMAND} -E copy_if_different $<TARGET_FILE:formpursuit_mpi> ${FORMPURSUIT_PYTHON_DIR}/libformpursuit_mpi.so
    DEPENDS formpursuit_mpi $<TARGET_FILE:formpursuit_mpi> VERBATIM)
  list(APPEND copied ${FORMPURSUIT_PYTHON_DIR}/libformpursuit_mpi.so)
endif()
add_custom_target(formpursuit_python_files ALL DEPENDS ${copied})
add_dependencies(formpursuit_python formpursuit_python_files)

# The pytest suite (python/tests) against the CLI, when pytest is installed. Not under the
# sanitizers: scripts/test configures the ASan build with FORMPURSUIT_PYTHON=OFF.
if(FORMPURSUIT_BUILD_TESTS)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import pytest, numpy"
                  RESULT_VARIABLE FORMPURSUIT_PYTEST_MISSING OUTPUT_QUIET ERROR_QUIET)
  if(FORMPURSUIT_PYTEST_MISSING EQUAL 0)
    add_test(NAME python_pytest
      COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_BINARY_DIR}/python PYTHONDONTWRITEBYTECODE=1
              FORMPURSUIT_BINARY=$<TARGET_FILE:formpursuit>
              ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python_pytest PROPERTIES TIMEOUT 300)
  endif()
endif()
