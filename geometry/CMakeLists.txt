# vp::geometry: the shared vertiport geometry kernel (closed form, FCL backend, OctoMap).
add_library(vp_geometry
  closed_form.cc
  distance_derivatives.cc
  shape.cc
  vertiport_structure.cc
  occupancy.cc)
add_library(vp::geometry ALIAS vp_geometry)
target_include_directories(vp_geometry PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(vp_geometry
  PUBLIC vp::base Eigen3::Eigen
  PRIVATE ${OCTOMAP_LIBRARIES})
target_include_directories(vp_geometry SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})

# vp::geometry_exact: the references the closed form is validated against, CGAL exact
# arithmetic and FCL as an independent backend. Only the validation tool, the tests and the
# benchmarks link it: CGAL and FCL never reach the simulation loop.
add_library(vp_geometry_exact exact_reference.cc fcl_backend.cc validation.cc)
add_library(vp::geometry_exact ALIAS vp_geometry_exact)
target_link_libraries(vp_geometry_exact PUBLIC vp::geometry PRIVATE CGAL::CGAL fcl)
