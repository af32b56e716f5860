texforge_module(pipeline DEPENDS core topology io capture prepare unwrap photo PRIVATE_LIBS TBB::tbb)
