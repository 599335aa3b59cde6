# python/: the Python module `evdenoise` (pybind11): the package evdenoise/ around the native part
# _evdenoise. Built into build/python/evdenoise/ (PYTHONPATH=build/python imports it) and installed
# into PREFIX/lib/python3/dist-packages/evdenoise/, Debian's layout. Debian's own Python
# (/usr/bin/python3) by default: it is the one whose numpy, pytest and Dask come from apt-get.
set(PYBIND11_FINDPYTHON ON)
if(NOT Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python 3 COMPONENTS Interpreter Development.Module REQUIRED)
find_package(pybind11 2.10 CONFIG REQUIRED)

set(EVD_PYTHON_PACKAGE ${PROJECT_BINARY_DIR}/python/evdenoise)
pybind11_add_module(evdenoise_python evdenoise_module.cpp)
target_link_libraries(evdenoise_python PRIVATE evdenoise::evdenoise)
set_target_properties(evdenoise_python PROPERTIES OUTPUT_NAME _evdenoise LIBRARY_OUTPUT_DIRECTORY ${EVD_PYTHON_PACKAGE})
if(EVD_SANITIZE MATCHES "undefined")
  target_compile_options(evdenoise_python PRIVATE -fno-sanitize=vptr)  # pybind11's casts, as TBB's (pipeline/)
endif()
configure_file(evdenoise/__init__.py ${EVD_PYTHON_PACKAGE}/__init__.py COPYONLY)

set(EVD_PYTHON_DESTINATION lib/python3/dist-packages/evdenoise)
install(TARGETS evdenoise_python LIBRARY DESTINATION ${EVD_PYTHON_DESTINATION})
install(FILES evdenoise/__init__.py DESTINATION ${EVD_PYTHON_DESTINATION})

if(EVD_BUILD_TESTS)
  set(EVD_PYTHON_TEST_ENV)
  if(EVD_SANITIZE)
    # An instrumented module in an uninstrumented interpreter: the sanitizers' runtimes are loaded
    # first; the interpreter's own allocations at exit are not leaks of ours.
    set(preload)
    foreach(runtime asan ubsan)
      if(EVD_SANITIZE MATCHES "address" AND runtime STREQUAL "asan" OR EVD_SANITIZE MATCHES "undefined" AND runtime STREQUAL "ubsan")
        execute_process(COMMAND ${CMAKE_CXX_COMPILER} -print-file-name=lib${runtime}.so OUTPUT_VARIABLE file OUTPUT_STRIP_TRAILING_WHITESPACE)
        list(APPEND preload ${file})
      endif()
    endforeach()
    string(REPLACE ";" ":" preload "${preload}")
    list(APPEND EVD_PYTHON_TEST_ENV "LD_PRELOAD=${preload}" "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()
  add_test(NAME Python.pytest COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  # A test pytest skips (a shared recording absent) shows the whole run as skipped, visibly.
  set_tests_properties(Python.pytest PROPERTIES SKIP_REGULAR_EXPRESSION "[0-9]+ skipped" ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;EVD_CLI=$<TARGET_FILE:evdenoise_cli>;EVD_SHARED_DATA_DIR=${PROJECT_SOURCE_DIR}/../shared/data;EVD_SOURCE_DIR=${PROJECT_SOURCE_DIR};EVD_BINARY_DIR=${PROJECT_BINARY_DIR};${EVD_PYTHON_TEST_ENV}")
endif()
