# app/: the evdenoise command-line program.
add_executable(evdenoise_cli main.cpp progress.cpp reader_flags.cpp info_command.cpp convert_command.cpp
  generate_command.cpp)
set_target_properties(evdenoise_cli PROPERTIES OUTPUT_NAME evdenoise)
target_link_libraries(evdenoise_cli PRIVATE evdenoise::evdenoise CLI11::CLI11)
install(TARGETS evdenoise_cli RUNTIME DESTINATION bin)
