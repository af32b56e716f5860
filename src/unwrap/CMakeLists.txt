texforge_module(unwrap DEPENDS core topology PRIVATE_LIBS Eigen3::Eigen texforge_cholmod TBB::tbb opencv_core opencv_imgproc)
# CGAL's exact predicates need -frounding-math; keep that flag to the one file that uses them.
add_library(texforge_unwrap_exact OBJECT exact/predicates.cpp)
target_include_directories(texforge_unwrap_exact PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(texforge_unwrap_exact PRIVATE CGAL::CGAL)
target_sources(texforge_unwrap PRIVATE $<TARGET_OBJECTS:texforge_unwrap_exact>)
# The predicates' object code needs CGAL's libraries (gmp, mpfr) at link time, not its flags.
target_link_libraries(texforge_unwrap PRIVATE $<LINK_ONLY:CGAL::CGAL>)
