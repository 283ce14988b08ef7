# imap_client: the C++ client library (imap::client); imap: the command-line client;
# examples/; and the CMake package so that another project can find_package(imap).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

add_library(imap_client client.cpp)
target_link_libraries(imap_client PUBLIC imap_protocol PRIVATE Boost::system Threads::Threads)
target_include_directories(imap_client PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/imap>)
set_target_properties(imap_client PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME client)
imap_set_warnings(imap_client)
# A sanitizer build's library needs the sanitizer runtimes in whatever links it, the installed
# package's consumers included.
if(IMAP_SANITIZE)
  target_link_options(imap_client INTERFACE -fsanitize=address,undefined)
endif()
add_library(imap::client ALIAS imap_client)

add_executable(imap cli/main.cpp cli/batch.cpp)
target_link_libraries(imap PRIVATE imap::client CLI11::CLI11 Threads::Threads)
imap_set_warnings(imap)

add_subdirectory(examples)

# Install + package config.
# Component imap_client: what find_package(imap) needs (cmake --install B --component imap_client).
install(TARGETS imap_client imap_protocol EXPORT imapTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT imap_client
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT imap_client)
install(TARGETS imap RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT imap_tools)
install(FILES client.h DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/imap/clients COMPONENT imap_client)
install(FILES
  ${PROJECT_SOURCE_DIR}/protocol/base64.h
  ${PROJECT_SOURCE_DIR}/protocol/error_codes.h
  ${PROJECT_SOURCE_DIR}/protocol/framing.h
  ${PROJECT_SOURCE_DIR}/protocol/message.h
  ${PROJECT_SOURCE_DIR}/protocol/params.h
  ${PROJECT_SOURCE_DIR}/protocol/version.h
  ${PROJECT_SOURCE_DIR}/protocol/wire_types.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/imap/protocol COMPONENT imap_client)
install(FILES
  ${PROJECT_SOURCE_DIR}/protocol/types/cancel.h
  ${PROJECT_SOURCE_DIR}/protocol/types/decompose.h
  ${PROJECT_SOURCE_DIR}/protocol/types/grasp_plan.h
  ${PROJECT_SOURCE_DIR}/protocol/types/hand_over.h
  ${PROJECT_SOURCE_DIR}/protocol/types/inspect.h
  ${PROJECT_SOURCE_DIR}/protocol/types/load_scene.h
  ${PROJECT_SOURCE_DIR}/protocol/types/pick_place.h
  ${PROJECT_SOURCE_DIR}/protocol/types/plan_path.h
  ${PROJECT_SOURCE_DIR}/protocol/types/scenes.h
  ${PROJECT_SOURCE_DIR}/protocol/types/status.h
  ${PROJECT_SOURCE_DIR}/protocol/types/task.h
  ${PROJECT_SOURCE_DIR}/protocol/types/update_scene.h
  ${PROJECT_SOURCE_DIR}/protocol/types/world.h
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/imap/protocol/types COMPONENT imap_client)
install(EXPORT imapTargets NAMESPACE imap:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/imap COMPONENT imap_client)
configure_package_config_file(imapConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/imapConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/imap)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/imapConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/imapConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/imapConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/imap COMPONENT imap_client)
