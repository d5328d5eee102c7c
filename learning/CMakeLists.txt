# vp::learning: DeepSet-PPO-GAE (DREAM) and the NNO baseline with LibTorch. Torch headers stay
# inside this folder's sources; the public headers (trainer.h, learned_controller.h) are plain.
add_library(vp_learning policy_net.cc policy_inference.cc policy_file.cc data_parallel.cc train_config.cc rollout.cc
            ppo.cc behaviour_cloning.cc checkpoint.cc trainer.cc fedavg.cc provenance.cc learned_controller.cc)
add_library(vp::learning ALIAS vp_learning)
target_include_directories(vp_learning PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
# zlib: the policy reader inflates deflated zip records to check their CRC-32.
find_package(ZLIB REQUIRED)
# BLAS: PolicyInference calls the sgemm LibTorch itself uses (the system BLAS).
find_package(BLAS REQUIRED)
target_link_libraries(vp_learning PUBLIC vp::core PRIVATE ${TORCH_LIBRARIES} ZLIB::ZLIB BLAS::BLAS)
