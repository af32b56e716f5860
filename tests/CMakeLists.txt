# Unit tests (GoogleTest, one executable) and end-to-end tests (shell scripts driving the CLI).
find_package(GTest REQUIRED)
find_package(meshoptimizer REQUIRED)  # optimize_test decodes meshopt streams
include(GoogleTest)

# Real data lives beside the repository in ../shared/data; a fresh user clone has none, and the
# tests that need it skip (GTEST_SKIP / exit 77) instead of failing.
set(TEXFORGE_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Shared real test data")

file(GLOB unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(texforge_tests ${unit_sources})
target_link_libraries(texforge_tests PRIVATE texforge_io texforge_optimize meshoptimizer::meshoptimizer texforge_topology texforge_unwrap texforge_raster texforge_fuse texforge_bake texforge_photo texforge_render texforge_web texforge_capture texforge_prepare texforge_weather texforge_edit texforge_pipeline nlohmann_json::nlohmann_json GTest::gtest_main)
target_link_libraries(texforge_tests PRIVATE ZLIB::ZLIB)  # png_write_test: checks the PNG stream with zlib itself
target_compile_definitions(texforge_tests PRIVATE
  TEXFORGE_SHARED_DATA="${TEXFORGE_SHARED_DATA}"
  TEXFORGE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TEXFORGE_BINARY="$<TARGET_FILE:texforge>")
gtest_discover_tests(texforge_tests DISCOVERY_TIMEOUT 60)

file(GLOB e2e_scripts CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/*.sh)
foreach(script IN LISTS e2e_scripts)
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME e2e.${name} COMMAND bash ${script})
  set_tests_properties(e2e.${name} PROPERTIES
    SKIP_RETURN_CODE 77
    ENVIRONMENT "TEXFORGE=$<TARGET_FILE:texforge>;TEXFORGE_SOURCE_DIR=${PROJECT_SOURCE_DIR};TEXFORGE_SHARED_DATA=${TEXFORGE_SHARED_DATA}")
endforeach()

# The Python module's pytest suite (tests/python; docs/python.md): skips (77) when the module was
# not built (TEXFORGE_PYTHON off, e.g. the sanitizer tree) or pytest is missing.
add_test(NAME python.module COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/python/run.sh)
set_tests_properties(python.module PROPERTIES
  SKIP_RETURN_CODE 77
  ENVIRONMENT "TEXFORGE=$<TARGET_FILE:texforge>;TEXFORGE_PYTHONPATH=${PROJECT_BINARY_DIR}/python;TEXFORGE_SOURCE_DIR=${PROJECT_SOURCE_DIR};TEXFORGE_SHARED_DATA=${TEXFORGE_SHARED_DATA}")
# batch_test: texforge batch's manifest parsing, hashes and log capture live in the CLI library.
target_link_libraries(texforge_tests PRIVATE texforge_cli)
