# io/: event core types, format detection, streaming readers and writers; and, for the lab,
# pictures, charts and graph-sample files.

# FlatBuffers headers for AEDAT 4.0, generated at build time by Debian's flatc from our schemas.
set(EVD_FBS io_header event_packet file_data_table frame)
set(EVD_FBS_OUT ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(EVD_FBS_HEADERS)
foreach(schema ${EVD_FBS})
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/formats/aedat4/${schema}.fbs)
  set(out ${EVD_FBS_OUT}/${schema}_generated.h)
  add_custom_command(OUTPUT ${out}
    COMMAND ${FLATC} --cpp --scoped-enums --no-warnings -o ${EVD_FBS_OUT} ${src}
    DEPENDS ${src}
    COMMENT "flatc: ${schema}.fbs")
  list(APPEND EVD_FBS_HEADERS ${out})
endforeach()
add_custom_target(evdenoise_io_flatbuffers DEPENDS ${EVD_FBS_HEADERS})

# The core: what a program that reads, writes and denoises events needs.
add_library(evdenoise_io STATIC
  event.cpp error.cpp format.cpp reader.cpp writer.cpp summary.cpp
  detail/byte_source.cpp detail/file_sink.cpp detail/compression.cpp detail/mat5_guard.cpp
  formats/text.cpp formats/aedat2.cpp formats/libcaer.cpp formats/aedat4.cpp
  formats/prophesee.cpp formats/hdf5.cpp formats/mat.cpp)
add_dependencies(evdenoise_io evdenoise_io_flatbuffers)
target_include_directories(evdenoise_io
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${EVD_FBS_OUT} ${HDF5_INCLUDE_DIRS})
target_link_libraries(evdenoise_io
  PUBLIC spdlog::spdlog
  PRIVATE flatbuffers::flatbuffers pugixml::pugixml PkgConfig::LZ4 zstd::libzstd_shared
          ${HDF5_C_LIBRARIES} PkgConfig::MATIO ZLIB::ZLIB nlohmann_json::nlohmann_json)
set_target_properties(evdenoise_io PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The lab's part: pictures and charts (cairo, libpng), APS frame folders, graph-sample files.
add_library(evdenoise_io_lab STATIC picture.cpp chart.cpp frame_source.cpp graph_dataset.cpp)
target_include_directories(evdenoise_io_lab PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(evdenoise_io_lab PUBLIC evdenoise_io PRIVATE ${HDF5_C_LIBRARIES} PkgConfig::CAIRO PNG::PNG ZLIB::ZLIB nlohmann_json::nlohmann_json)
set_target_properties(evdenoise_io_lab PROPERTIES POSITION_INDEPENDENT_CODE ON)
