# The Python module `texforge` (docs/python.md): _texforge (texforge_module.cpp, the only file that
# includes pybind11) linked with the CLI library, next to a copy of the pure-Python package, so
#   PYTHONPATH=build/python /usr/bin/python3 -c 'import texforge'
# works from the build tree; `cmake --install build` puts both under TEXFORGE_PYTHON_INSTALL_DIR.
set(TEXFORGE_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages" CACHE STRING
    "Where cmake --install puts the texforge package (relative to CMAKE_INSTALL_PREFIX)")
set(package_dir ${PROJECT_BINARY_DIR}/python/texforge)
pybind11_add_module(_texforge MODULE NO_EXTRAS texforge_module.cpp)
target_link_libraries(_texforge PRIVATE texforge_cli)
target_compile_definitions(_texforge PRIVATE TEXFORGE_VERSION="${PROJECT_VERSION}")
set_target_properties(_texforge PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${package_dir} CXX_VISIBILITY_PRESET hidden
                                           VISIBILITY_INLINES_HIDDEN ON)
set(package_files __init__.py __init__.pyi py.typed dask_batch.py)
foreach(f ${package_files})
  configure_file(texforge/${f} ${package_dir}/${f} COPYONLY)
endforeach()
install(TARGETS _texforge LIBRARY DESTINATION ${TEXFORGE_PYTHON_INSTALL_DIR}/texforge)
list(TRANSFORM package_files PREPEND ${CMAKE_CURRENT_SOURCE_DIR}/texforge/)
install(FILES ${package_files} DESTINATION ${TEXFORGE_PYTHON_INSTALL_DIR}/texforge)
# texforge-dask (texforge/dask_batch.py): a launcher in the build tree that finds the package there,
# and the installed one (the package from TEXFORGE_PYTHON_INSTALL_DIR).
set(TEXFORGE_DASK_PACKAGE_PARENT ${PROJECT_BINARY_DIR}/python)
configure_file(texforge-dask.in ${PROJECT_BINARY_DIR}/texforge-dask @ONLY FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE
               GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
set(TEXFORGE_DASK_PACKAGE_PARENT ${CMAKE_INSTALL_PREFIX}/${TEXFORGE_PYTHON_INSTALL_DIR})
configure_file(texforge-dask.in ${PROJECT_BINARY_DIR}/python/install/texforge-dask @ONLY)
install(PROGRAMS ${PROJECT_BINARY_DIR}/python/install/texforge-dask DESTINATION bin)
