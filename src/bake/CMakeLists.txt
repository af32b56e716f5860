texforge_module(bake DEPENDS core PRIVATE_LIBS embree TBB::tbb)
