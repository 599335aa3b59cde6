# app/: the command-line programs: evdenoise, and the trainer evdenoise-train (with libtorch), a
# program of its own so that evdenoise starts without loading libtorch.
add_library(evdenoise_app_common STATIC program.cpp progress.cpp sample_report.cpp)
target_link_libraries(evdenoise_app_common PUBLIC evdenoise::lab CLI11::CLI11)

add_executable(evdenoise_cli main.cpp trainer_launch.cpp commands.cpp reader_flags.cpp info_command.cpp convert_command.cpp
  generate_command.cpp model_command.cpp filter_command.cpp denoiser_flags.cpp bench_command.cpp inject_command.cpp render_command.cpp simulate_command.cpp label_command.cpp dataset_command.cpp eval_command.cpp eval_report.cpp)
set_target_properties(evdenoise_cli PROPERTIES OUTPUT_NAME evdenoise)
target_link_libraries(evdenoise_cli PRIVATE evdenoise_app_common nlohmann_json::nlohmann_json)
install(FILES ${PROJECT_SOURCE_DIR}/data/models/default.safetensors ${PROJECT_SOURCE_DIR}/data/models/README.md DESTINATION share/evdenoise/models)
install(TARGETS evdenoise_cli RUNTIME DESTINATION bin)

if(Torch_FOUND)
  add_executable(evdenoise_train train_main.cpp train_command.cpp)
  set_target_properties(evdenoise_train PROPERTIES OUTPUT_NAME evdenoise-train)
  target_link_libraries(evdenoise_train PRIVATE evdenoise_app_common evdenoise_training)
  # The commit a model was trained from is recorded in it (git describe of this source tree).
  target_compile_definitions(evdenoise_train PRIVATE EVD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  install(TARGETS evdenoise_train RUNTIME DESTINATION bin)
endif()
