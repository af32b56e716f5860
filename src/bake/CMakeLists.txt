texforge_module(bake DEPENDS core unwrap PRIVATE_LIBS embree TBB::tbb)
