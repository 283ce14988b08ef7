# Helpers shared by every IMAP target: warnings (errors in our own code) and
# one library per core area, picked up by glob so that a new file needs no
# CMake edit.

function(imap_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                         -Wnon-virtual-dtor -Wno-deprecated-declarations)
  if(IMAP_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()

# imap_add_core_area(<area> DEPS <targets...>)
# Builds core/<area>/*.cpp into the library imap_<area> (alias imap::<area>).
function(imap_add_core_area area)
  cmake_parse_arguments(ARG "" "" "DEPS" ${ARGN})
  file(GLOB _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${area}/*.cpp)
  if(_sources)
    add_library(imap_${area} ${_sources})
    target_link_libraries(imap_${area} PUBLIC ${ARG_DEPS})
    target_include_directories(imap_${area} PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
    imap_set_warnings(imap_${area})
  else()
    add_library(imap_${area} INTERFACE)
    target_link_libraries(imap_${area} INTERFACE ${ARG_DEPS})
    target_include_directories(imap_${area} INTERFACE $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
  endif()
  add_library(imap::${area} ALIAS imap_${area})
endfunction()

# imap_add_test_area(<name> <dir> LIBS <targets...>)
# One GoogleTest executable per tests/ folder: tests/<dir>/*_test.cpp.
function(imap_add_test_area name dir)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  file(GLOB_RECURSE _sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  if(NOT _sources)
    return()
  endif()
  add_executable(imap_${name}_tests ${_sources})
  target_link_libraries(imap_${name}_tests PRIVATE ${ARG_LIBS} imap_test_support GTest::gtest GTest::gmock GTest::gtest_main)
  imap_set_warnings(imap_${name}_tests)
  gtest_discover_tests(imap_${name}_tests DISCOVERY_TIMEOUT 60
                       PROPERTIES ENVIRONMENT "IMAP_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()
