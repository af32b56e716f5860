texforge_module(topology DEPENDS core PRIVATE_LIBS TBB::tbb)
