# stages/: the nodes of the dataflow (sources, index, graph builder, inference, filters, sinks), and
# the lab's stages that make labelled data.
# The core: the pipeline's stages and the classical filters.
add_library(evdenoise_stages STATIC
  neighbourhood_index.cpp graph_builder.cpp shard_stage.cpp noise_rate.cpp support_counts.cpp adaptive_threshold.cpp hot_pixel_memory.cpp probe.cpp pixel_activity.cpp stream_measures.cpp event_measures.cpp
  filters/event_filter.cpp filters/neighbour_support.cpp filters/liu.cpp filters/khodamoradi.cpp
  filters/yang.cpp filters/refractory.cpp filters/hotpixel.cpp)
target_include_directories(evdenoise_stages PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(evdenoise_stages PUBLIC evdenoise_io evdenoise_model)
set_target_properties(evdenoise_stages PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The lab's part: labelled data (synthetic scenes, noise injection, the DVS simulator, KoGTL with
# OpenCV), graph sampling and the metrics.
add_library(evdenoise_stages_lab STATIC synthetic_scene.cpp noise_injection.cpp dvs_simulator.cpp kogtl.cpp graph_sampling.cpp metrics.cpp)
target_link_libraries(evdenoise_stages_lab PUBLIC evdenoise_stages evdenoise_io_lab PRIVATE ${OpenCV_IMGPROC_LIBRARIES} nanoflann::nanoflann)
# Debian ships OpenCV's per-module -dev packages without a CMake config: headers and libraries by hand.
target_include_directories(evdenoise_stages_lab SYSTEM PRIVATE ${OpenCV_INCLUDE_DIR})
set_target_properties(evdenoise_stages_lab PROPERTIES POSITION_INDEPENDENT_CODE ON)
# GCC 12 warns inside avx512fintrin.h when Eigen's Umeyama is inlined here: the false
# -Wmaybe-uninitialized of bug 105593 (see model/) and a -Warray-bounds on 16-float packet loads
# in branches that 2-row matrices never take (the ASan run executes this code and sees none).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(kogtl.cpp PROPERTIES COMPILE_OPTIONS "-Wno-maybe-uninitialized;-Wno-uninitialized;-Wno-array-bounds")
endif()
