# Read-speed benchmark against peer libraries; built only with -DTEXFORGE_BENCH=ON and run by hand
# through bench/io_read.sh (not part of CI). Peers: Debian's libtinyobjloader-dev and
# libassimp-dev.
find_package(tinyobjloader CONFIG REQUIRED)
find_package(assimp CONFIG REQUIRED)

add_executable(io_read_bench io_read_bench.cpp)
target_link_libraries(io_read_bench PRIVATE texforge_io tinyobjloader::tinyobjloader assimp::assimp)

# Per-format drivers the reader helpers wrote (bench/obj_read_bench.cpp, ply_stl_read_bench.cpp,
# ...), when present: one executable each, same libraries.
file(GLOB extra_benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
list(REMOVE_ITEM extra_benches ${CMAKE_CURRENT_SOURCE_DIR}/io_read_bench.cpp)
foreach(source IN LISTS extra_benches)
  get_filename_component(name ${source} NAME_WE)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE texforge_io tinyobjloader::tinyobjloader assimp::assimp)
endforeach()
