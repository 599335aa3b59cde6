# pipeline/: the oneTBB flow graph that wires the stages, and the embedding API; and the lab's
# evaluation harness.
add_library(evdenoise_pipeline STATIC denoiser.cpp shipped_model.cpp latency_histogram.cpp)
# The shipped model is found under the installed prefix, or in this source tree.
set_source_files_properties(shipped_model.cpp PROPERTIES COMPILE_DEFINITIONS EVD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_include_directories(evdenoise_pipeline PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_include_directories(evdenoise_pipeline PRIVATE ${CONCURRENTQUEUE_INCLUDE_DIR})
target_link_libraries(evdenoise_pipeline PUBLIC evdenoise_stages evdenoise_model TBB::tbb)
set_target_properties(evdenoise_pipeline PROPERTIES POSITION_INDEPENDENT_CODE ON)
# oneTBB 2021.8's flow graph casts a task to its derived type after destroying it
# (graph_task::destruct_and_deallocate), which UBSan's vptr check reports on every message.
# The check stays on everywhere else; TBB's templates are instantiated only in this target.
if(EVD_SANITIZE MATCHES "undefined")
  target_compile_options(evdenoise_pipeline PRIVATE -fno-sanitize=vptr)
endif()

# The lab's part: every method decided and scored on labelled streams (evdenoise eval).
add_library(evdenoise_pipeline_lab STATIC evaluation.cpp)
target_link_libraries(evdenoise_pipeline_lab PUBLIC evdenoise_pipeline evdenoise_stages_lab)
set_target_properties(evdenoise_pipeline_lab PROPERTIES POSITION_INDEPENDENT_CODE ON)
if(EVD_SANITIZE MATCHES "undefined")
  target_compile_options(evdenoise_pipeline_lab PRIVATE -fno-sanitize=vptr)
endif()
