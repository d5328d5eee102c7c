# vp::base: the bottom layer that geometry/ and core/ both sit on: reading validated YAML
# configuration, config fields declared once in a table (param_table.h), writing files
# atomically, deterministic random numbers (header-only rng.h).
add_library(vp_base config_reader.cc param_table.cc atomic_file.cc manifested_directory.cc format.cc
            point_line.cc crc32.cc byte_io.cc)
add_library(vp::base ALIAS vp_base)
target_include_directories(vp_base PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(vp_base PUBLIC yaml-cpp Eigen3::Eigen nlohmann_json::nlohmann_json)
