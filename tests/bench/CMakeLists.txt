# All benchmarks in one program so that one run prints one JSON file
# (deploy/bench.sh). Each *_bench.cpp registers its own BENCHMARKs.
file(GLOB _bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
if(_bench_sources)
  add_executable(imap_bench ${_bench_sources})
  target_link_libraries(imap_bench PRIVATE imap::geometry imap::scene imap::grasp imap::decomposition imap::tasks imap::planning imap::server imap_test_support benchmark::benchmark benchmark::benchmark_main)
  target_compile_definitions(imap_bench PRIVATE IMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  imap_set_warnings(imap_bench)
endif()
