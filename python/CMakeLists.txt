# The `canopy` Python package: python/canopy (pure Python) and its C++ core _canopy (pybind11),
# laid out together under ${CMAKE_BINARY_DIR}/python so that PYTHONPATH=build/release/python
# imports it without pip. Debian's own python3 (it sees Debian's numpy and PyYAML).
if(EXISTS /usr/bin/python3 AND NOT DEFINED Python_EXECUTABLE)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

set(CANOPY_PYTHON_DIR ${CMAKE_BINARY_DIR}/python)
pybind11_add_module(canopy_python NO_EXTRAS canopy_module.cc)
set_target_properties(canopy_python PROPERTIES OUTPUT_NAME _canopy
                      LIBRARY_OUTPUT_DIRECTORY ${CANOPY_PYTHON_DIR}/canopy)
target_link_libraries(canopy_python PRIVATE canopy::experiments)
canopy_set_warnings(canopy_python)

# The pure-Python part next to the module, refreshed on every build.
add_custom_command(TARGET canopy_python POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/canopy/__init__.py
          ${CANOPY_PYTHON_DIR}/canopy/__init__.py)

if(CANOPY_BUILD_TESTS)
  add_test(NAME python_api
    COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(python_api PROPERTIES TIMEOUT 900
    ENVIRONMENT "PYTHONPATH=${CANOPY_PYTHON_DIR};CANOPY_EXE=$<TARGET_FILE:canopy>")
endif()
