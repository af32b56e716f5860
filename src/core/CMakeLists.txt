texforge_module(core PRIVATE_LIBS TBB::tbb)  # TBB: compute_normals over the faces in parallel
