# vp::geometry: the shared vertiport geometry kernel (closed form, FCL backend, OctoMap).
add_library(vp_geometry
  closed_form.cc
  vertiport_structure.cc
  fcl_backend.cc
  occupancy.cc)
add_library(vp::geometry ALIAS vp_geometry)
target_include_directories(vp_geometry PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(vp_geometry
  PUBLIC vp::base Eigen3::Eigen
  PRIVATE fcl ${OCTOMAP_LIBRARIES})
target_include_directories(vp_geometry SYSTEM PRIVATE ${OCTOMAP_INCLUDE_DIRS})

# vp::geometry_exact: CGAL exact-arithmetic ground truth. Only the validation tool and the
# tests link it: CGAL headers never reach the simulation loop.
add_library(vp_geometry_exact exact_reference.cc validation.cc)
add_library(vp::geometry_exact ALIAS vp_geometry_exact)
target_link_libraries(vp_geometry_exact PUBLIC vp::geometry PRIVATE CGAL::CGAL)
