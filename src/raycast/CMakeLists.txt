texforge_module(raycast DEPENDS core PRIVATE_LIBS embree)
