# Builds inside the IMAP tree (CI) and stand-alone against an installed IMAP:
#   cmake -S clients/examples -B build-example -DCMAKE_PREFIX_PATH=<prefix>
cmake_minimum_required(VERSION 3.25)
if(NOT TARGET imap::client)
  project(imap_examples LANGUAGES CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  find_package(imap REQUIRED)
endif()
find_package(Threads REQUIRED)
foreach(example imap_demo imap_supervisor imap_grasp_sweep imap_deadline)
  add_executable(${example} ${example}.cpp)
  target_link_libraries(${example} PRIVATE imap::client Threads::Threads)
endforeach()
