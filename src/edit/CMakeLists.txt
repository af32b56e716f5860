texforge_module(edit DEPENDS core topology raster unwrap PRIVATE_LIBS TBB::tbb)
