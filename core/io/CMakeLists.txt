# vp::io: reading validated YAML configuration and writing files atomically.
add_library(vp_io config_reader.cc atomic_file.cc format.cc point_line.cc crc32.cc)
add_library(vp::io ALIAS vp_io)
target_include_directories(vp_io PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(vp_io PUBLIC yaml-cpp Eigen3::Eigen)
