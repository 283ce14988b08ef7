# End-to-end tests: start imapd on an ephemeral port and talk to it through the client
# library and the `imap` CLI; plus the HAProxy test (two replicas behind haproxy).
file(GLOB _e2e_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
add_executable(imap_e2e_tests ${_e2e_sources})
target_link_libraries(imap_e2e_tests PRIVATE imap::client imap::geometry imap::scene imap_test_support GTest::gtest GTest::gtest_main Threads::Threads)
target_compile_definitions(imap_e2e_tests PRIVATE
  IMAP_E2E_IMAPD="$<TARGET_FILE:imapd>" IMAP_E2E_CLI="$<TARGET_FILE:imap>"
  IMAP_E2E_EXAMPLES_DIR="$<TARGET_FILE_DIR:imap_supervisor>")
target_include_directories(imap_e2e_tests PRIVATE ${PROJECT_SOURCE_DIR})
add_dependencies(imap_e2e_tests imapd imap imap_demo imap_supervisor imap_grasp_sweep imap_deadline)
imap_set_warnings(imap_e2e_tests)
gtest_discover_tests(imap_e2e_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS e2e)

add_test(NAME e2e.haproxy
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/haproxy_test.sh $<TARGET_FILE:imapd> $<TARGET_FILE:imap>
          ${CMAKE_CURRENT_SOURCE_DIR}/../../deploy/haproxy/haproxy.cfg)
set_tests_properties(e2e.haproxy PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 120 LABELS e2e)

add_test(NAME e2e.find_package
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/find_package_test.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} $<TARGET_FILE:imapd>)
set_tests_properties(e2e.find_package PROPERTIES TIMEOUT 300 LABELS e2e)
