# Fuzz targets (libFuzzer) and their corpus replays.
# Each target fuzz_<name>.cpp is built twice:
#  - always, as imap_fuzz_replay_<name> (with replay_main.cpp): ctest's fuzz.replay.<name> runs
#    every input of corpus/<name> (the checked-in seeds and everything worth keeping that a
#    fuzzing run found) and crashes/<name> (reproducers of fixed findings) once;
#  - with -DIMAP_FUZZ=ON (clang only), as the libFuzzer program imap_fuzz_<name>:
#    `deploy/fuzz.sh <name> SECONDS` builds and runs it.
function(imap_add_fuzz name source)
  cmake_parse_arguments(ARG "" "" "LIBS;DEFS" ${ARGN})
  set(_inputs ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/crashes/${name})
    list(APPEND _inputs ${CMAKE_CURRENT_SOURCE_DIR}/crashes/${name})
  endif()
  set(_targets imap_fuzz_replay_${name})
  add_executable(imap_fuzz_replay_${name} ${source} replay_main.cpp)
  if(IMAP_FUZZ)
    add_executable(imap_fuzz_${name} ${source})
    target_link_options(imap_fuzz_${name} PRIVATE -fsanitize=fuzzer)
    list(APPEND _targets imap_fuzz_${name})
  endif()
  foreach(_t ${_targets})
    target_link_libraries(${_t} PRIVATE ${ARG_LIBS} imap::protocol)
    target_include_directories(${_t} PRIVATE ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR})
    target_compile_definitions(${_t} PRIVATE IMAP_SOURCE_DIR="${PROJECT_SOURCE_DIR}" ${ARG_DEFS})
    imap_set_warnings(${_t})
  endforeach()
  add_test(NAME fuzz.replay.${name} COMMAND imap_fuzz_replay_${name} ${_inputs})
  set_tests_properties(fuzz.replay.${name} PROPERTIES LABELS fuzz TIMEOUT 600
    ENVIRONMENT "LSAN_OPTIONS=suppressions=${CMAKE_CURRENT_SOURCE_DIR}/lsan.supp")
endfunction()

imap_add_fuzz(framing fuzz_framing.cpp)
imap_add_fuzz(wire_types fuzz_wire_types.cpp)
foreach(_format stl obj ply off glb dae)
  imap_add_fuzz(mesh_${_format} fuzz_mesh.cpp LIBS imap::geometry DEFS IMAP_FUZZ_MESH_FORMAT="${_format}")
endforeach()
imap_add_fuzz(scene fuzz_scene.cpp LIBS imap::scene)
imap_add_fuzz(urdf fuzz_urdf.cpp LIBS imap::robot)
imap_add_fuzz(sidecar fuzz_sidecar.cpp LIBS imap::robot)
imap_add_fuzz(srdf fuzz_srdf.cpp LIBS imap::robot)
imap_add_fuzz(roadmap_cache fuzz_roadmap_cache.cpp LIBS imap::planning imap::scene)
imap_add_fuzz(methods fuzz_methods.cpp LIBS imap::server)
