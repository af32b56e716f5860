# texforge_cli: every subcommand and the command line itself (run_cli), as a library, so that
# texforge batch and the Python module run commands in-process; the texforge executable is main.cpp.
file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(REMOVE_ITEM app_sources ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(texforge_cli STATIC ${app_sources})
target_include_directories(texforge_cli PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(texforge_cli PUBLIC texforge_io texforge_optimize texforge_topology texforge_unwrap texforge_bake texforge_fuse texforge_photo texforge_render texforge_pipeline texforge_prepare texforge_weather texforge_edit texforge_web texforge_web_page CLI11::CLI11 nlohmann_json::nlohmann_json TBB::tbb)
target_compile_definitions(texforge_cli PRIVATE TEXFORGE_VERSION="${PROJECT_VERSION}")
add_executable(texforge main.cpp)
target_link_libraries(texforge PRIVATE texforge_cli)
set_target_properties(texforge PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
# texforge batch: content hashes of job inputs (SHA-256, Debian's libssl-dev), only in apps/batch_job.cpp.
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(texforge_cli PRIVATE OpenSSL::Crypto)
