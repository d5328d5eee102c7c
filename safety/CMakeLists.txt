# vp::safety: the Ipopt safety projection layer (paper eq. 10-11) around any controller.
# Ipopt headers stay in the .cc files: the public headers compile without them.
add_library(vp_safety projection.cc ipopt_projection.cc safety_layer.cc safety_spec.cc)
add_library(vp::safety ALIAS vp_safety)
target_include_directories(vp_safety PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(vp_safety PUBLIC vp::core PRIVATE PkgConfig::IPOPT nlohmann_json::nlohmann_json)
