texforge_module(bake DEPENDS core unwrap raycast PRIVATE_LIBS TBB::tbb)
