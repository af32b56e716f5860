texforge_module(core)
