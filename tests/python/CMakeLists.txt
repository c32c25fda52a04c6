# Python tests (needs GLVL_BUILD_PYTHON): pytest on the glvl package assembled in the build tree,
# one CTest test per file (python/<file without test_>), and `pip install .` into a fresh virtual
# environment (python/pip_install; downloads scikit-build-core and numpy, a few minutes the first
# time, seconds after that).
find_package(Python 3.8 REQUIRED COMPONENTS Interpreter)

execute_process(COMMAND "${Python_EXECUTABLE}" -c "import numpy, pytest"
                RESULT_VARIABLE glvl_python_modules OUTPUT_QUIET ERROR_QUIET)
if(NOT glvl_python_modules EQUAL 0)
  message(WARNING "glvl: ${Python_EXECUTABLE} lacks numpy or pytest, so the python/ tests "
                  "will fail; install python3-numpy and python3-pytest or configure with "
                  "-DPython_EXECUTABLE=/usr/bin/python3")
endif()

set(environment
  "PYTHONPATH=${PROJECT_BINARY_DIR}/bindings/python"
  "GLVL_SOURCE_DIR=${PROJECT_SOURCE_DIR}"
  "PYTHONDONTWRITEBYTECODE=1")
# The command-line tools, for the tests that compare the module with them.
if(TARGET glvl-localize)
  list(APPEND environment "GLVL_LOCALIZE=$<TARGET_FILE:glvl-localize>")
endif()
if(TARGET glvl-simulate)
  list(APPEND environment "GLVL_SIMULATE=$<TARGET_FILE:glvl-simulate>")
endif()

set(files camera config errors feature georef gil localize_vs_cli numpy readme_example retrieval
          simulation stubs training)
foreach(file ${files})
  add_test(NAME python/${file}
           COMMAND "${Python_EXECUTABLE}" -m pytest -q -rs -p no:cacheprovider
                   "${CMAKE_CURRENT_SOURCE_DIR}/test_${file}.py"
           WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}")
  set_tests_properties(python/${file} PROPERTIES ENVIRONMENT "${environment}" TIMEOUT 300)
endforeach()

add_test(NAME python/pip_install
         COMMAND "${CMAKE_CURRENT_SOURCE_DIR}/pip_install_test.sh" "${PROJECT_SOURCE_DIR}"
                 "${PROJECT_BINARY_DIR}" "${Python_EXECUTABLE}")
set_tests_properties(python/pip_install PROPERTIES TIMEOUT 1800 LABELS "network;slow")
