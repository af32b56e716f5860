find_package(meshoptimizer REQUIRED)
# libwebp (Debian libwebp-dev) has no CMake package: the header and the library.
find_path(WEBP_INCLUDE_DIR webp/encode.h REQUIRED)
find_library(WEBP_LIBRARY webp REQUIRED)
texforge_module(optimize DEPENDS core io PRIVATE_LIBS meshoptimizer::meshoptimizer ${WEBP_LIBRARY} nlohmann_json::nlohmann_json)
target_include_directories(texforge_optimize SYSTEM PRIVATE ${WEBP_INCLUDE_DIR})
