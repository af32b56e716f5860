texforge_module(io DEPENDS core PRIVATE_LIBS PNG::PNG ZLIB::ZLIB TBB::tbb JPEG::JPEG TIFF::TIFF OpenEXR::OpenEXR ${STB_LIBRARY} TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json
  meshoptimizer::meshoptimizer ${WEBP_LIBRARY} draco::draco)
target_include_directories(texforge_io SYSTEM PRIVATE ${WEBP_INCLUDE_DIR})
