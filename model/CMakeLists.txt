# model/: the GNN-Transformer (Eigen) and its safetensors weights.
add_library(evdenoise_model STATIC safetensors.cpp gnn_transformer.cpp noise_calibration.cpp operating_point.cpp stream_inputs.cpp metadata.cpp)
target_include_directories(evdenoise_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(evdenoise_model PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
# -fno-math-errno lets sqrt vectorise; no other fast-math: results must stay reproducible.
target_compile_options(evdenoise_model PRIVATE -fno-math-errno)
# GCC 12 reports false -W(maybe-)uninitialized inside its own avx512fintrin.h when Eigen's
# AVX-512 kernels are inlined (GCC bug 105593); stages/kogtl.cpp (Eigen's Umeyama) is the other place.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(evdenoise_model PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
endif()
set_target_properties(evdenoise_model PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The libtorch twin of the model, for training and as the Eigen model's oracle (optional).
if(Torch_FOUND)
  add_library(evdenoise_training STATIC training/torch_model.cpp training/trainer.cpp)
  target_include_directories(evdenoise_training PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
  target_link_libraries(evdenoise_training PUBLIC evdenoise_model evdenoise_io_lab ${TORCH_LIBRARIES})
  target_compile_definitions(evdenoise_training PUBLIC EVD_HAVE_TORCH=1)
endif()
