# Read-speed benchmark against peer libraries; built only with -DTEXFORGE_BENCH=ON and run by hand
# through bench/io_read.sh (not part of CI). Peers: Debian's libtinyobjloader-dev and
# libassimp-dev.
# The peers are optional: without them the other benchmarks still build.
find_package(tinyobjloader CONFIG QUIET)
find_package(assimp CONFIG QUIET)
if(tinyobjloader_FOUND AND assimp_FOUND)
  add_executable(io_read_bench io_read_bench.cpp)
  target_link_libraries(io_read_bench PRIVATE texforge_io tinyobjloader::tinyobjloader assimp::assimp)
else()
  message(STATUS "bench: libtinyobjloader-dev / libassimp-dev not installed: no io_read_bench")
endif()

# Mesh decimation for bench/unwrap.sh's "decimated to 4,500 faces" cases (Debian's
# libmeshoptimizer-dev).
find_package(meshoptimizer CONFIG REQUIRED)
add_executable(decimate decimate.cpp)
target_link_libraries(decimate PRIVATE texforge_io meshoptimizer::meshoptimizer)

# compute_tangents against Blender's MikkTSpace (bench/tangents.sh); needs only texforge.
add_executable(tangents_compare tangents_compare.cpp)
target_link_libraries(tangents_compare PRIVATE texforge_core)

# Relief measure of bench/morph.sh: the fused texture's added luminance against the scan's
# raking-light relief (texforge render).
add_executable(relief_score relief_score.cpp)
target_link_libraries(relief_score PRIVATE texforge_io texforge_render)

# Procedural vertex colours for the shared scans (bench/morph.sh's colour where a scan has none).
add_executable(colorize colorize.cpp)
target_link_libraries(colorize PRIVATE texforge_io)

# prepare's isotropic remeshing on its own (time and peak memory for bench/RESULTS.md).
add_executable(remesh_bench remesh.cpp)
target_link_libraries(remesh_bench PRIVATE texforge_io texforge_prepare)

# weather/'s intrinsic decomposition against Color Retinex and trivial baselines on the Blender
# ground truth of bench/weather/make_intrinsic_scenes.py (bench/weather_intrinsic.sh).
add_executable(weather_intrinsic weather_intrinsic.cpp)
target_link_libraries(weather_intrinsic PRIVATE texforge_io texforge_weather)

# Shape from shading of weather/ (bench/weather_sfs.sh): tsai-shah vs multiscale on analytic
# height fields and on the Blender Cycles scenes of /work/weather-gt.
add_executable(weather_sfs weather_sfs.cpp)
target_link_libraries(weather_sfs PRIVATE texforge_io texforge_weather nlohmann_json::nlohmann_json)

# weathering_degree_map on real photos and blends through known degree fields
# (bench/weather_degree.sh, bench/results_weather_degree.md).
add_executable(weather_degree_bench weather_degree.cpp)
target_link_libraries(weather_degree_bench PRIVATE texforge_io texforge_weather opencv_core opencv_imgproc nlohmann_json::nlohmann_json)
