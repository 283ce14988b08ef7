# The planning library: one static library per area, dependencies one way.
imap_add_core_area(common DEPS Eigen3::Eigen fmt::fmt)
imap_add_core_area(geometry DEPS imap::common assimp::assimp embree Qhull::qhullcpp Qhull::qhull_r)
# CGAL stays inside a few geometry .cpp files (see core/geometry/*_cgal.cpp).
target_link_libraries(imap_geometry PRIVATE CGAL::CGAL)
