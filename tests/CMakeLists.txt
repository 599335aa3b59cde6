# tests/: GoogleTest suite. Recordings are read from ../shared/data beside the project (or from
# $EVD_SHARED_DATA); tests that need one skip with a message saying so when it is absent.
include(GoogleTest)
add_executable(evdenoise_tests
  support.cpp
  io/event_core_test.cpp
  io/format_detection_test.cpp
  io/recordings_test.cpp
  io/round_trip_test.cpp
  io/bad_input_test.cpp
  io/text_test.cpp
  io/aedat2_test.cpp
  io/aedat3_test.cpp
  io/evt3_test.cpp
  io/hdf5_test.cpp
  io/aedat4_test.cpp
  io/network_test.cpp
  io/fuzz_regressions_test.cpp
  io/picture_test.cpp
  model/golden_test.cpp
  model/model_file_test.cpp
  model/noise_calibration_test.cpp
  stages/index_test.cpp
  stages/noise_injection_test.cpp
  stages/pixel_poisson_test.cpp
  model/forward_pass_test.cpp
  stages/dvs_simulator_test.cpp
  stages/kogtl_test.cpp
  stages/graph_sampling_test.cpp
  stages/recycling_pool_test.cpp
  stages/noise_rate_test.cpp
  stages/support_counts_test.cpp
  stages/time_base_test.cpp
  stages/adaptive_threshold_test.cpp
  stages/hot_pixel_memory_test.cpp
  stages/pixel_activity_test.cpp
  stages/metrics_test.cpp
  stages/filters_test.cpp
  pipeline/denoiser_test.cpp
  pipeline/latency_histogram_test.cpp
  pipeline/time_inside_test.cpp
  pipeline/shed_rule_test.cpp
  pipeline/embedding_api_test.cpp
  pipeline/shipped_model_quality_test.cpp
  pipeline/evaluation_test.cpp
  app/programs_test.cpp
  app/live_streams_test.cpp)
target_link_libraries(evdenoise_tests PRIVATE evdenoise::lab GTest::gtest_main ${HDF5_C_LIBRARIES} nlohmann_json::nlohmann_json)
target_include_directories(evdenoise_tests PRIVATE ${HDF5_INCLUDE_DIRS})
target_compile_definitions(evdenoise_tests PRIVATE
  EVD_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  EVD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  EVD_CLI_PATH="$<TARGET_FILE:evdenoise_cli>"
  EVD_BINARY_DIR="${PROJECT_BINARY_DIR}"
  EVD_CXX_COMPILER="${CMAKE_CXX_COMPILER}"
  EVD_SANITIZE="${EVD_SANITIZE}")
# The forward pass's per-instruction-set objects, whose symbols a test reads.
set(EVD_FORWARD_OBJECT_FILES)
foreach(variant ${EVD_FORWARD_VARIANTS})
  list(APPEND EVD_FORWARD_OBJECT_FILES $<TARGET_OBJECTS:evdenoise_forward_${variant}>)
endforeach()
target_compile_definitions(evdenoise_tests PRIVATE "EVD_FORWARD_OBJECTS=\"$<JOIN:${EVD_FORWARD_OBJECT_FILES},|>\"")
if(EVD_BUILD_EXAMPLES)
  # What an embedding program links: the example that denoises a file, built against evdenoise::evdenoise.
  target_compile_definitions(evdenoise_tests PRIVATE EVD_EMBEDDING_EXAMPLE_PATH="$<TARGET_FILE:denoise_file>")
endif()
# The tests that hold the pipeline to the wall clock (shedding, deadlines, time-outs) run alone:
# `ctest -j2` would otherwise run another test on the second of two cores beside them, and a
# pause that the test means to be calm is then not.
set(EVD_WALL_CLOCK_TESTS "Denoiser.*Shed*:Denoiser.*Deadline*:Denoiser.*Lateness*:Denoiser.*Budget*:Denoiser.*Overload*:NetworkStream.*Stalled*:NetworkStream.*TimesOut*")
gtest_discover_tests(evdenoise_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "-${EVD_WALL_CLOCK_TESTS}"
  PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
gtest_discover_tests(evdenoise_tests DISCOVERY_TIMEOUT 60 TEST_FILTER "${EVD_WALL_CLOCK_TESTS}"
  PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]" RUN_SERIAL TRUE)

# Allocations counted: a program of its own, since it replaces operator new for the whole process.
add_executable(evdenoise_allocation_tests support.cpp pipeline/allocation_test.cpp)
target_link_libraries(evdenoise_allocation_tests PRIVATE evdenoise::lab GTest::gtest_main nlohmann_json::nlohmann_json)
target_compile_definitions(evdenoise_allocation_tests PRIVATE
  EVD_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
  EVD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  EVD_CLI_PATH="$<TARGET_FILE:evdenoise_cli>")
gtest_discover_tests(evdenoise_allocation_tests DISCOVERY_TIMEOUT 60)

# The libtorch twin of the model and the trainer: a program of its own, so that the main suite's
# many short test processes do not each load libtorch.
if(Torch_FOUND)
  add_executable(evdenoise_torch_tests support.cpp model/torch_parity_test.cpp)
  target_link_libraries(evdenoise_torch_tests PRIVATE evdenoise::lab evdenoise_training GTest::gtest_main nlohmann_json::nlohmann_json)
  target_compile_definitions(evdenoise_torch_tests PRIVATE
    EVD_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    EVD_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    EVD_CLI_PATH="$<TARGET_FILE:evdenoise_cli>")
  gtest_discover_tests(evdenoise_torch_tests DISCOVERY_TIMEOUT 120 PROPERTIES SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]")
endif()
