# meshoptimizer, libwebp and Draco are found in the top-level CMakeLists.txt (io uses them too).
texforge_module(optimize DEPENDS core io PRIVATE_LIBS meshoptimizer::meshoptimizer draco::draco nlohmann_json::nlohmann_json)
