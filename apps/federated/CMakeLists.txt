# vp::federated: FedAvg across vertiport edge servers (`vertiport train --federated`), over the
# ranks of apps/ranks. Plain C++: the trainer's torch stays inside learning/.
add_library(vp_federated federation.cc)
add_library(vp::federated ALIAS vp_federated)
target_include_directories(vp_federated PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(vp_federated PUBLIC vp::learning vp::core PRIVATE vp::ranks nlohmann_json::nlohmann_json)
