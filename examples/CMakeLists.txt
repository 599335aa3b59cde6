# examples/: short programs that use the library as an embedding program would.
add_executable(count_events count_events.cpp)
target_link_libraries(count_events PRIVATE evdenoise::evdenoise)

add_executable(denoise_file denoise_file.cpp)
target_link_libraries(denoise_file PRIVATE evdenoise::evdenoise)
