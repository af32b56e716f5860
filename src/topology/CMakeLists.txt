texforge_module(topology DEPENDS core)
