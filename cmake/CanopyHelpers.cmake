# Helpers shared by every folder: warnings, libraries, tests.

set(CANOPY_WARNINGS -Wall -Wextra -Wpedantic)
# GCC 12 reports false -Wrestrict errors inside libstdc++ for `"literal" + std::string`
# (GCC bug 105329, fixed in GCC 13); every other -Wall warning stays on.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND CANOPY_WARNINGS -Wno-restrict)
endif()

function(canopy_set_warnings target)
  target_compile_options(${target} PRIVATE ${CANOPY_WARNINGS})
  if(CANOPY_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# canopy_add_library(NAME SOURCES a.cc b.cc DEPS dep1 dep2 [PRIVATE_DEPS ...])
# Creates canopy_NAME with include root at the repository top, so headers are
# included as "folder/file.h".
function(canopy_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(canopy_${name} ${ARG_SOURCES})
  add_library(canopy::${name} ALIAS canopy_${name})
  target_include_directories(canopy_${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(canopy_${name} PUBLIC ${ARG_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  canopy_set_warnings(canopy_${name})
endfunction()

# canopy_add_test(NAME SOURCES a_test.cc DEPS canopy::x)
# One GoogleTest executable per source folder, registered with CTest.
function(canopy_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE CANOPY_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  canopy_set_warnings(${name})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT ${ARG_TIMEOUT})
endfunction()
