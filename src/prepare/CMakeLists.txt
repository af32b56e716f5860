find_package(meshoptimizer REQUIRED)
texforge_module(prepare DEPENDS core topology PRIVATE_LIBS meshoptimizer::meshoptimizer TBB::tbb)
