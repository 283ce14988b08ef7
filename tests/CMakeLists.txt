include(GoogleTest)

# Shared test helpers: locating ../shared/data and the source tree.
add_library(imap_test_support INTERFACE)
target_include_directories(imap_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(imap_test_support INTERFACE
  IMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Sanitizer builds run several times slower: tests scale their planning time limits by this.
if(IMAP_SANITIZE)
  target_compile_definitions(imap_test_support INTERFACE IMAP_TEST_TIME_SCALE=8)
  # GCC's -Wmaybe-uninitialized misfires on ASan-instrumented libstdc++ internals (std::regex's
  # std::function state in the tests' log matching); the warning stays on in every other build.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
endif()

imap_add_test_area(common core/common LIBS imap::common)
imap_add_test_area(geometry core/geometry LIBS imap::geometry CGAL::CGAL fcl)
imap_add_test_area(protocol protocol LIBS imap::protocol)
imap_add_test_area(server server LIBS imap::server)
add_subdirectory(e2e)
add_subdirectory(python)  # the Python client and the docs' examples against a live imapd
imap_add_test_area(robot core/robot LIBS imap::robot)
imap_add_test_area(scene core/scene LIBS imap::scene)
imap_add_test_area(grasp core/grasp LIBS imap::grasp)
imap_add_test_area(decomposition core/decomposition LIBS imap::decomposition)
imap_add_test_area(tasks core/tasks LIBS imap::tasks)

if(IMAP_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
imap_add_test_area(planning core/planning LIBS imap::planning imap::grasp)
add_subdirectory(fuzz)
