# Benchmarks against peer libraries (configure with -DTEXFORGE_BENCH=ON).
find_package(tinyobjloader CONFIG REQUIRED)
find_package(assimp CONFIG REQUIRED)

# OBJ reading: texforge vs tinyobjloader vs assimp on the same file.
add_executable(obj_read_bench obj_read_bench.cpp)
target_link_libraries(obj_read_bench PRIVATE texforge_io tinyobjloader::tinyobjloader assimp::assimp)
