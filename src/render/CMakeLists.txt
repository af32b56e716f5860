texforge_module(render DEPENDS core PRIVATE_LIBS TBB::tbb)
