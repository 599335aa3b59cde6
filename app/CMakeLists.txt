# app/: the command-line programs. `evdenoise`, the front, holds the commands that need only the
# library and starts in milliseconds; it hands the lab's commands (and bench, for its charts) to
# evdenoise-lab (OpenCV, cairo, HDF5 graph files) and `train` to evdenoise-train (libtorch), both
# beside it (command_homes.cpp).
add_library(evdenoise_app_common STATIC program.cpp progress.cpp reader_flags.cpp live_flags.cpp denoiser_flags.cpp commands.cpp)
target_link_libraries(evdenoise_app_common PUBLIC evdenoise::evdenoise CLI11::CLI11)

add_executable(evdenoise_cli main.cpp command_homes.cpp info_command.cpp convert_command.cpp generate_command.cpp
  filter_command.cpp inject_command.cpp)
set_target_properties(evdenoise_cli PROPERTIES OUTPUT_NAME evdenoise)
# The synthetic scene and the noise injection come from the lab's stages, which need none of the
# lab's libraries: --as-needed keeps those out of the front program.
target_link_options(evdenoise_cli PRIVATE LINKER:--as-needed)
target_link_libraries(evdenoise_cli PRIVATE evdenoise_app_common evdenoise_stages_lab nlohmann_json::nlohmann_json)
install(FILES ${PROJECT_SOURCE_DIR}/data/models/default.safetensors ${PROJECT_SOURCE_DIR}/data/models/README.md DESTINATION share/evdenoise/models)

add_executable(evdenoise_lab_cli lab_main.cpp command_homes.cpp sample_report.cpp render_command.cpp simulate_command.cpp
  label_command.cpp dataset_command.cpp eval_command.cpp eval_report.cpp model_command.cpp bench_command.cpp cpu_watch.cpp)
set_target_properties(evdenoise_lab_cli PROPERTIES OUTPUT_NAME evdenoise-lab)
target_link_libraries(evdenoise_lab_cli PRIVATE evdenoise_app_common evdenoise::lab nlohmann_json::nlohmann_json)
# The front program runs the others: building it builds them.
add_dependencies(evdenoise_cli evdenoise_lab_cli)
install(TARGETS evdenoise_cli evdenoise_lab_cli RUNTIME DESTINATION bin)

if(Torch_FOUND)
  add_executable(evdenoise_train train_main.cpp train_command.cpp sample_report.cpp)
  set_target_properties(evdenoise_train PROPERTIES OUTPUT_NAME evdenoise-train)
  target_link_libraries(evdenoise_train PRIVATE evdenoise_app_common evdenoise::lab evdenoise_training)
  # The commit a model was trained from is recorded in it (git describe of this source tree).
  target_compile_definitions(evdenoise_train PRIVATE EVD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  install(TARGETS evdenoise_train RUNTIME DESTINATION bin)
endif()
