# model/: the GNN-Transformer (Eigen) and its safetensors weights.
add_library(evdenoise_model STATIC safetensors.cpp gnn_transformer.cpp)
target_include_directories(evdenoise_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_link_libraries(evdenoise_model PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
# -fno-math-errno lets sqrt vectorise; no other fast-math: results must stay reproducible.
target_compile_options(evdenoise_model PRIVATE -fno-math-errno)
set_target_properties(evdenoise_model PROPERTIES POSITION_INDEPENDENT_CODE ON)
