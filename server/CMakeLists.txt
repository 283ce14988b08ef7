# imap_server: sessions, dispatcher, worker pool, handlers (a library, for tests);
# imapd: the daemon.
include(GNUInstallDirs)
file(GLOB _server_sources CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/handlers/*.cpp)
list(REMOVE_ITEM _server_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(imap_server ${_server_sources})
target_link_libraries(imap_server PUBLIC
  imap::protocol imap::common imap::geometry imap::scene imap::grasp imap::decomposition imap::planning imap::tasks
  Boost::system Threads::Threads spdlog::spdlog fmt::fmt CLI11::CLI11)
target_include_directories(imap_server PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_compile_definitions(imap_server PRIVATE
  IMAP_DEFAULT_MODELS_ROOT="${PROJECT_SOURCE_DIR}/deploy/models"
  IMAP_DEFAULT_SCENE="${PROJECT_SOURCE_DIR}/deploy/scenes/default.json")
imap_set_warnings(imap_server)
add_library(imap::server ALIAS imap_server)

add_executable(imapd main.cpp)
target_link_libraries(imapd PRIVATE imap::server)
imap_set_warnings(imapd)
install(TARGETS imapd RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT imap_daemon)
