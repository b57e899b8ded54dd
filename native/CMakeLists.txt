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

pybind11_add_module(intaglio_native src/bindings.cpp src/bind_toolpath.cpp src/bind_voronoi.cpp
                    src/bind_simulation.cpp)
target_link_libraries(intaglio_native PRIVATE intaglio_core)
if(DEFINED SKBUILD_PROJECT_VERSION)
  target_compile_definitions(intaglio_native PRIVATE INTAGLIO_VERSION="${SKBUILD_PROJECT_VERSION}")
endif()
install(TARGETS intaglio_native LIBRARY DESTINATION .)
