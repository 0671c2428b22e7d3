# The Python module nrmf: pybind11 bindings over nrmf_host for the system Python
# (/usr/bin/python3), built into build/python/nrmf beside the package's .py files, and its pytest
# suites as ctest entries (one per file, so ctest -j runs them side by side).
set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for (Debian's, with python3-numpy)")
set(PYBIND11_FINDPYTHON ON)
find_package(Python COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.6 CONFIG)
if(NOT pybind11_FOUND OR NOT Python_FOUND)
  set(why "the Python module needs pybind11-dev and python3-dev (scripts/setup.sh installs them)")
  if(DEFINED ENV{CI})
    message(FATAL_ERROR "${why}")
  endif()
  message(WARNING "${why}; building without it")
  return()
endif()

set(pkg ${CMAKE_BINARY_DIR}/python/nrmf)
# NO_EXTRAS: no link-time optimisation, which would redo the static libraries' code generation.
pybind11_add_module(_nrmf NO_EXTRAS
  src/module.cpp
  src/arrays.cpp
  src/fields.cpp
  src/motion_io.cpp
  src/tasks.cpp
)
target_include_directories(_nrmf PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(_nrmf PRIVATE nrmf_host)
target_compile_definitions(_nrmf PRIVATE NRMF_VERSION="${PROJECT_VERSION}" NRMF_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
set_target_properties(_nrmf PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${pkg})

set(py_sources __init__.py torch.py)
set(py_outputs "")
foreach(f ${py_sources})
  add_custom_command(OUTPUT ${pkg}/${f}
    COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/nrmf/${f} ${pkg}/${f}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/nrmf/${f}
    VERBATIM)
  list(APPEND py_outputs ${pkg}/${f})
endforeach()
add_custom_target(nrmf_python ALL DEPENDS ${py_outputs} _nrmf)

if(NRMF_BUILD_TESTS)
  set(py_env "PYTHONPATH=${CMAKE_BINARY_DIR}/python" "NRMF_BINARY=$<TARGET_FILE:nrmf>" "NRMF_SOURCE_DIR=${CMAKE_SOURCE_DIR}"
             "NRMF_TEST_DATA=${NRMF_DEFAULT_DATA}")
  foreach(suite fields motion tasks torch examples split user body)
    add_test(NAME Python.${suite} COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider
             ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_${suite}.py)
    set_tests_properties(Python.${suite} PROPERTIES LABELS cpu ENVIRONMENT "${py_env}")
  endforeach()
  # pip install . into a fresh venv, reusing this build (python/tests/pip_install.sh).
  add_test(NAME Python.pip_install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/tests/pip_install.sh ${CMAKE_BINARY_DIR})
  set_tests_properties(Python.pip_install PROPERTIES LABELS cpu)
endif()
