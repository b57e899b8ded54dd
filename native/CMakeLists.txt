cmake_minimum_required(VERSION 3.25)
project(intaglio_native LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Threads REQUIRED)
find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG REQUIRED)

# The engine proper: every subsystem's sources, no Python. The bindings live
# on top of it: bindings.cpp (the module) and one file per subsystem moved out of it.
# The engine proper has nothing of Python in it, so one archive serves every Python
# ABI: INTAGLIO_CORE_ARCHIVE names one built by this same toolchain and flags (the
# Makefile's cp313 wheel links the cp311 wheel's, which halves the second build).
set(INTAGLIO_CORE_ARCHIVE "" CACHE FILEPATH "a prebuilt intaglio_core archive from the same toolchain")
if(INTAGLIO_CORE_ARCHIVE)
  if(NOT EXISTS "${INTAGLIO_CORE_ARCHIVE}")
    message(FATAL_ERROR "INTAGLIO_CORE_ARCHIVE ${INTAGLIO_CORE_ARCHIVE} does not exist")
  endif()
  add_library(intaglio_core STATIC IMPORTED)
  set_target_properties(intaglio_core PROPERTIES IMPORTED_LOCATION "${INTAGLIO_CORE_ARCHIVE}")
  target_include_directories(intaglio_core INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(intaglio_core INTERFACE Threads::Threads)
else()
  file(GLOB_RECURSE INTAGLIO_CORE_SOURCES CONFIGURE_DEPENDS
       ${CMAKE_CURRENT_SOURCE_DIR}/src/*/*.cpp)
  add_library(intaglio_core STATIC ${INTAGLIO_CORE_SOURCES})
  target_include_directories(intaglio_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(intaglio_core PUBLIC Threads::Threads)
  if(MSVC)
    target_compile_options(intaglio_core PRIVATE /W4 /fp:precise)
  else()
    # -ffp-contract=off: no fused multiply-add, so results are the same bits
    # whatever the compiler decides to fuse (determinism across builds).
    target_compile_options(intaglio_core PRIVATE -Wall -Wextra -ffp-contract=off)
  endif()
endif()

pybind11_add_module(intaglio_native src/bindings.cpp src/bind_toolpath.cpp src/bind_voronoi.cpp
                    src/bind_simulation.cpp)
target_link_libraries(intaglio_native PRIVATE intaglio_core)
if(DEFINED SKBUILD_PROJECT_VERSION)
  target_compile_definitions(intaglio_native PRIVATE INTAGLIO_VERSION="${SKBUILD_PROJECT_VERSION}")
endif()
install(TARGETS intaglio_native LIBRARY DESTINATION .)
