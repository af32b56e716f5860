texforge_module(unwrap DEPENDS core topology PRIVATE_LIBS Eigen3::Eigen texforge_cholmod TBB::tbb opencv_core opencv_imgproc)
# CGAL's exact predicates need -frounding-math; keep that flag to the one file that uses them.
add_library(texforge_unwrap_exact OBJECT exact/predicates.cpp)
target_include_directories(texforge_unwrap_exact PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(texforge_unwrap_exact PRIVATE CGAL::CGAL)
target_sources(texforge_unwrap PRIVATE $<TARGET_OBJECTS:texforge_unwrap_exact>)
# CGAL's exact fallback uses GMP/MPFR numbers; link them (without CGAL's compile flags).
find_library(GMP_LIBRARY gmp REQUIRED)
find_library(MPFR_LIBRARY mpfr REQUIRED)
target_link_libraries(texforge_unwrap PRIVATE ${MPFR_LIBRARY} ${GMP_LIBRARY})
