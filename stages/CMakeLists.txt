# stages/: the nodes of the dataflow (sources, index, graph builder, inference, filters, sinks).
add_library(evdenoise_stages STATIC synthetic_scene.cpp noise_injection.cpp dvs_simulator.cpp neighbourhood_index.cpp graph_builder.cpp shard_stage.cpp)
target_link_libraries(evdenoise_stages PUBLIC evdenoise_io evdenoise_model)
set_target_properties(evdenoise_stages PROPERTIES POSITION_INDEPENDENT_CODE ON)
