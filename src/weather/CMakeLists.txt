texforge_module(weather DEPENDS core raster io PRIVATE_LIBS Eigen3::Eigen TBB::tbb opencv_core opencv_imgproc nanoflann::nanoflann nlohmann_json::nlohmann_json)
