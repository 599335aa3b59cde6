# pipeline/: the oneTBB flow graph that wires the stages, and the embedding API.
add_library(evdenoise_pipeline STATIC denoiser.cpp)
target_include_directories(evdenoise_pipeline PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
target_include_directories(evdenoise_pipeline PRIVATE ${CONCURRENTQUEUE_INCLUDE_DIR})
target_link_libraries(evdenoise_pipeline PUBLIC evdenoise_stages evdenoise_model TBB::tbb)
set_target_properties(evdenoise_pipeline PROPERTIES POSITION_INDEPENDENT_CODE ON)
