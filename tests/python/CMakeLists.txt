# Python tests, run by ctest (deploy/test.sh): the Python client package clients/python against a
# live imapd (tests/python/test_*.py) and the docs' example requests (tests/docs/test_docs.py).
# The interpreter is the system's python3 (the one deploy/setup.sh provisions with pip and wheel),
# else the first python3 on PATH; -DIMAP_PYTHON3=... picks another.
find_program(IMAP_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(IMAP_PYTHON3 NAMES python3)
if(NOT IMAP_PYTHON3)
  message(WARNING "python3 not found: the Python client and docs tests are not registered")
  return()
endif()

set(_py_env IMAP_IMAPD=$<TARGET_FILE:imapd> IMAP_SOURCE_DIR=${PROJECT_SOURCE_DIR} PYTHONDONTWRITEBYTECODE=1)
if(IMAP_SANITIZE)
  list(APPEND _py_env IMAP_TEST_TIME_SCALE=8)  # as the C++ tests (tests/CMakeLists.txt)
endif()
foreach(_suite client examples install)
  add_test(NAME python.${_suite}
    COMMAND ${CMAKE_COMMAND} -E env ${_py_env} ${IMAP_PYTHON3} -m unittest -v test_${_suite}
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python.${_suite} PROPERTIES TIMEOUT 600 LABELS "python;e2e")
endforeach()

add_test(NAME docs.examples
  COMMAND ${CMAKE_COMMAND} -E env ${_py_env} ${IMAP_PYTHON3} -m unittest -v test_docs
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}/tests/docs)
set_tests_properties(docs.examples PROPERTIES TIMEOUT 600 LABELS "python;e2e;docs")
