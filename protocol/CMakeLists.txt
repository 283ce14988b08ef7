include(GNUInstallDirs)
# imap_protocol: the wire format (JSON-RPC 2.0 over newline-delimited TCP). Depends on
# nlohmann_json only — never on core — so clients can use it without the planner.
add_library(imap_protocol
  base64.cpp
  error_codes.cpp
  framing.cpp
  message.cpp
  params.cpp
  types/cancel.cpp
  types/decompose.cpp
  types/grasp_plan.cpp
  types/hand_over.cpp
  types/inspect.cpp
  types/load_scene.cpp
  types/pick_place.cpp
  types/plan_path.cpp
  types/result_fields.cpp
  types/scenes.cpp
  types/status.cpp
  types/task.cpp
  types/update_scene.cpp
  types/world.cpp
  wire_types.cpp)
target_link_libraries(imap_protocol PUBLIC nlohmann_json::nlohmann_json)
target_include_directories(imap_protocol PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/imap>)
set_target_properties(imap_protocol PROPERTIES POSITION_INDEPENDENT_CODE ON EXPORT_NAME protocol)
imap_set_warnings(imap_protocol)
add_library(imap::protocol ALIAS imap_protocol)
