# CMake toolchain for the engine wheels that ship in the extension zip: zig's
# clang (PyPI ziglang, found through the ZIG environment variable) targeting
# glibc 2.28 with libc++ linked statically, so the wheels are manylinux_2_28.
set(CMAKE_C_COMPILER ${CMAKE_CURRENT_LIST_DIR}/zig-cc)
set(CMAKE_CXX_COMPILER ${CMAKE_CURRENT_LIST_DIR}/zig-c++)
set(CMAKE_AR ${CMAKE_CURRENT_LIST_DIR}/zig-ar CACHE FILEPATH "zig's archiver")
set(CMAKE_RANLIB ${CMAKE_CURRENT_LIST_DIR}/zig-ranlib CACHE FILEPATH "zig's ranlib")
# No link-time optimisation: pybind11 would otherwise add -flto, which makes zig
# rebuild libc++ as bitcode and the link take minutes, for no measurable speed
# (the engine proper, intaglio_core, is not LTO-compiled in any build).
set(CMAKE_INTERPROCEDURAL_OPTIMIZATION OFF)
