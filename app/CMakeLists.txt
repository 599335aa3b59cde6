# app/: the evdenoise command-line program.
add_executable(evdenoise_cli main.cpp commands.cpp progress.cpp reader_flags.cpp info_command.cpp convert_command.cpp
  generate_command.cpp model_command.cpp filter_command.cpp denoiser_flags.cpp bench_command.cpp inject_command.cpp render_command.cpp simulate_command.cpp label_command.cpp dataset_command.cpp eval_command.cpp eval_report.cpp sample_report.cpp)
set_target_properties(evdenoise_cli PROPERTIES OUTPUT_NAME evdenoise)
target_link_libraries(evdenoise_cli PRIVATE evdenoise::evdenoise CLI11::CLI11 nlohmann_json::nlohmann_json)
if(Torch_FOUND)
  target_sources(evdenoise_cli PRIVATE train_command.cpp)
  target_link_libraries(evdenoise_cli PRIVATE evdenoise_training)
endif()
# The shipped model is found beside the installed program, or in this source tree.
target_compile_definitions(evdenoise_cli PRIVATE EVD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
install(FILES ${PROJECT_SOURCE_DIR}/data/models/default.safetensors ${PROJECT_SOURCE_DIR}/data/models/README.md DESTINATION share/evdenoise/models)
install(TARGETS evdenoise_cli RUNTIME DESTINATION bin)
