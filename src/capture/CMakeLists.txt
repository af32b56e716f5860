texforge_module(capture DEPENDS core PRIVATE_LIBS TBB::tbb opencv_core opencv_imgproc)
