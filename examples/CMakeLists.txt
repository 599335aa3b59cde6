# examples/: short programs that use the library as an embedding program would. Built with the
# project, or on their own against an installed evdenoise, as any other project would:
#   cmake -S examples -B build-examples -DCMAKE_PREFIX_PATH=PREFIX [-DEVD_EXAMPLES_STATIC=ON]
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  cmake_minimum_required(VERSION 3.25)
  project(evdenoise_examples LANGUAGES CXX)
  option(EVD_EXAMPLES_STATIC "Link libevdenoise.a instead of libevdenoise.so" OFF)
  find_package(evdenoise REQUIRED)
  if(EVD_EXAMPLES_STATIC)
    set(EVD_EXAMPLES_LIBRARY evdenoise::evdenoise_static)
  else()
    set(EVD_EXAMPLES_LIBRARY evdenoise::evdenoise)
  endif()
else()
  set(EVD_EXAMPLES_LIBRARY evdenoise::evdenoise)
endif()

add_executable(count_events count_events.cpp)
target_link_libraries(count_events PRIVATE ${EVD_EXAMPLES_LIBRARY})

add_executable(denoise_file denoise_file.cpp)
target_link_libraries(denoise_file PRIVATE ${EVD_EXAMPLES_LIBRARY})
