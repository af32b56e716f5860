# libFuzzer targets, one per mesh reader, one per camera file parser, one for image decoding,
# landmarks, per-vertex value files, HTTP requests and texforge optimize's GLB transform. Built only with
# -DTEXFORGE_FUZZ=ON and clang; the top-level CMakeLists already compiles all code with
# -fsanitize=fuzzer-no-link,address,undefined. Run them through scripts/fuzz.
set(TEXFORGE_FUZZ_FORMATS obj ply off stl vrml gltf glb)
set(TEXFORGE_FUZZ_TARGETS "")
foreach(format IN LISTS TEXFORGE_FUZZ_FORMATS)
  add_executable(fuzz_${format} fuzz_mesh.cpp)
  target_compile_definitions(fuzz_${format} PRIVATE TEXFORGE_FUZZ_FORMAT=${format})
  target_link_libraries(fuzz_${format} PRIVATE texforge_io)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  list(APPEND TEXFORGE_FUZZ_TARGETS fuzz_${format})
endforeach()

set(TEXFORGE_FUZZ_CAMERA_FORMATS colmap middlebury bundler mve openmvs json)
foreach(format IN LISTS TEXFORGE_FUZZ_CAMERA_FORMATS)
  add_executable(fuzz_cameras_${format} fuzz_cameras.cpp)
  target_compile_definitions(fuzz_cameras_${format} PRIVATE TEXFORGE_FUZZ_CAMERA_FORMAT=${format})
  target_link_libraries(fuzz_cameras_${format} PRIVATE texforge_io)
  target_link_options(fuzz_cameras_${format} PRIVATE -fsanitize=fuzzer)
  list(APPEND TEXFORGE_FUZZ_TARGETS fuzz_cameras_${format})
endforeach()

add_executable(fuzz_landmarks fuzz_landmarks.cpp)
target_link_libraries(fuzz_landmarks PRIVATE texforge_io)
target_link_options(fuzz_landmarks PRIVATE -fsanitize=fuzzer)
list(APPEND TEXFORGE_FUZZ_TARGETS fuzz_landmarks)

add_executable(fuzz_vertex_values fuzz_vertex_values.cpp)
target_link_libraries(fuzz_vertex_values PRIVATE texforge_io)
target_link_options(fuzz_vertex_values PRIVATE -fsanitize=fuzzer)
list(APPEND TEXFORGE_FUZZ_TARGETS fuzz_vertex_values)

add_executable(fuzz_image fuzz_image.cpp)
target_link_libraries(fuzz_image PRIVATE texforge_io)
target_link_options(fuzz_image PRIVATE -fsanitize=fuzzer)
list(APPEND TEXFORGE_FUZZ_TARGETS fuzz_image)

add_executable(fuzz_http fuzz_http.cpp)
target_link_libraries(fuzz_http PRIVATE texforge_web)
target_link_options(fuzz_http PRIVATE -fsanitize=fuzzer)
list(APPEND TEXFORGE_FUZZ_TARGETS fuzz_http)

add_executable(fuzz_optimize fuzz_optimize.cpp)
target_link_libraries(fuzz_optimize PRIVATE texforge_optimize)
target_link_options(fuzz_optimize PRIVATE -fsanitize=fuzzer)
list(APPEND TEXFORGE_FUZZ_TARGETS fuzz_optimize)

add_custom_target(fuzz_all DEPENDS ${TEXFORGE_FUZZ_TARGETS})
