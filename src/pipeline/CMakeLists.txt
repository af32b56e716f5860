texforge_module(pipeline DEPENDS core topology raster io capture prepare unwrap photo raycast bake fuse weather PRIVATE_LIBS TBB::tbb)
