# bench/: Google Benchmark programs. They read ../shared/data when it is there.
add_executable(evdenoise_bench_io io_read_bench.cpp)
target_link_libraries(evdenoise_bench_io PRIVATE evdenoise::lab benchmark::benchmark)
target_compile_definitions(evdenoise_bench_io PRIVATE EVD_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data")

add_executable(evdenoise_bench_stages stages_bench.cpp)
target_link_libraries(evdenoise_bench_stages PRIVATE evdenoise::lab benchmark::benchmark)
target_compile_definitions(evdenoise_bench_stages PRIVATE EVD_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data" EVD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(evdenoise_bench_filters filters_bench.cpp)
target_link_libraries(evdenoise_bench_filters PRIVATE evdenoise::lab benchmark::benchmark)
target_compile_definitions(evdenoise_bench_filters PRIVATE EVD_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data" EVD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
