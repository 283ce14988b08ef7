# The planning library: one static library per area, dependencies one way.
imap_add_core_area(common DEPS Eigen3::Eigen fmt::fmt)
imap_add_core_area(geometry DEPS imap::common assimp::assimp embree Qhull::qhullcpp Qhull::qhull_r)
# CGAL stays inside a few geometry .cpp files (see core/geometry/*_cgal.cpp).
target_link_libraries(imap_geometry PRIVATE CGAL::CGAL)
# nlohmann_json parses glTF in core/geometry/mesh_parse_gltf.cpp.
target_link_libraries(imap_geometry PRIVATE nlohmann_json::nlohmann_json)
imap_add_core_area(robot DEPS imap::geometry urdfdom::urdfdom_model nlohmann_json::nlohmann_json)
imap_add_core_area(scene DEPS imap::robot fcl)
imap_add_core_area(decomposition DEPS imap::geometry)
# CGAL stays inside core/decomposition/exact_cgal.cpp.
target_link_libraries(imap_decomposition PRIVATE CGAL::CGAL)
imap_add_core_area(grasp DEPS imap::geometry imap::scene imap::decomposition fcl Qhull::qhullcpp Qhull::qhull_r)
imap_add_core_area(planning DEPS imap::scene imap::robot ${OMPL_LIBRARIES})
target_include_directories(imap_planning SYSTEM PUBLIC ${OMPL_INCLUDE_DIR})
imap_add_core_area(tasks DEPS imap::grasp imap::planning imap::decomposition imap::scene imap::robot imap::geometry)
