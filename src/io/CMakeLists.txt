texforge_module(io DEPENDS core PRIVATE_LIBS opencv_core opencv_imgproc opencv_imgcodecs TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json)
