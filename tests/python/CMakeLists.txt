# The Python readers (python/respgate): session files, the plots of scripts/plot_session.py, and
# respgatectl export read back. Run as /usr/bin/python3 (Debian's, with python3-numpy and
# python3-matplotlib), label python. The sessions they read are made once by the fixture
# (make_sessions.sh: respgate-sim-session, respgated --replay-fast recording, respgatectl replay).
set(RESPGATE_SYSTEM_PYTHON /usr/bin/python3)
if(NOT EXISTS ${RESPGATE_SYSTEM_PYTHON})
  message(STATUS "tests/python: /usr/bin/python3 not found, the python tests are not registered")
  return()
endif()
set(sessions_dir ${CMAKE_CURRENT_BINARY_DIR}/sessions)
set(python_env
  "CYCLONEDDS_URI=${RESPGATE_LOOPBACK_URI}"
  "RESPGATE_BINARY_DIR=${CMAKE_BINARY_DIR}"
  "RESPGATE_PY_SESSIONS=${sessions_dir}"
  "PYTHONDONTWRITEBYTECODE=1")

add_test(NAME python_sessions_fixture
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/make_sessions.sh ${CMAKE_BINARY_DIR} ${sessions_dir})
set_tests_properties(python_sessions_fixture PROPERTIES
  FIXTURES_SETUP python_sessions TIMEOUT 120 LABELS "python" ENVIRONMENT "${python_env}")

foreach(name session plot export)
  add_test(NAME python_${name} COMMAND ${RESPGATE_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.py)
  set_tests_properties(python_${name} PROPERTIES
    FIXTURES_REQUIRED python_sessions TIMEOUT 60 LABELS "python" ENVIRONMENT "${python_env}")
endforeach()
