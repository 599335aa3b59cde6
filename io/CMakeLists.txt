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
  detail/byte_source.cpp detail/socket.cpp detail/packet_server.cpp detail/file_sink.cpp detail/compression.cpp detail/install_location.cpp detail/hdf5_component.cpp
  formats/text.cpp formats/aedat2.cpp formats/libcaer.cpp formats/aedat4.cpp formats/prophesee.cpp)
add_dependencies(evdenoise_io evdenoise_io_flatbuffers)
target_include_directories(evdenoise_io
  PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${EVD_FBS_OUT})
target_link_libraries(evdenoise_io
  PUBLIC spdlog::spdlog
  PRIVATE flatbuffers::flatbuffers pugixml::pugixml PkgConfig::LZ4 zstd::libzstd_shared nlohmann_json::nlohmann_json ${CMAKE_DL_LIBS})
set_target_properties(evdenoise_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Where the core looks for the HDF5 component besides the prefix of the binary that holds it.
set_source_files_properties(detail/hdf5_component.cpp PROPERTIES COMPILE_DEFINITIONS
  "EVD_BINARY_DIR=\"${PROJECT_BINARY_DIR}\";EVD_INSTALL_PREFIX=\"${CMAKE_INSTALL_PREFIX}\"")

# The HDF5 component: the HDF5 and MAT formats, which the core loads when a file needs them
# (detail/hdf5_component.hpp). Its objects, for programs that link them (the fuzzers), and the
# component itself, with its own copy of the core's code that it uses (--exclude-libs: nothing of
# the core is exported, so it works the same beside the static and the shared library).
add_library(evdenoise_hdf5_formats OBJECT formats/hdf5.cpp formats/mat.cpp detail/mat5_guard.cpp hdf5_component.cpp)
target_include_directories(evdenoise_hdf5_formats PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(evdenoise_hdf5_formats PUBLIC evdenoise_io ${HDF5_C_LIBRARIES} PkgConfig::MATIO ZLIB::ZLIB)
set_target_properties(evdenoise_hdf5_formats PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(evdenoise_hdf5 MODULE)
target_link_libraries(evdenoise_hdf5 PRIVATE evdenoise_hdf5_formats)
target_link_options(evdenoise_hdf5 PRIVATE LINKER:--exclude-libs,ALL)
if(NOT EVD_SANITIZE AND NOT EVD_BUILD_FUZZERS)  # clang leaves its sanitizers' runtime to the program
  target_link_options(evdenoise_hdf5 PRIVATE LINKER:--no-undefined)
endif()
set_target_properties(evdenoise_hdf5 PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/evdenoise)

# The lab's part: pictures and charts (cairo, libpng), APS frame folders, graph-sample files.
add_library(evdenoise_io_lab STATIC picture.cpp chart.cpp frame_source.cpp graph_dataset.cpp)
target_include_directories(evdenoise_io_lab PRIVATE ${HDF5_INCLUDE_DIRS})
target_link_libraries(evdenoise_io_lab PUBLIC evdenoise_io PRIVATE ${HDF5_C_LIBRARIES} PkgConfig::CAIRO PNG::PNG ZLIB::ZLIB nlohmann_json::nlohmann_json)
set_target_properties(evdenoise_io_lab PROPERTIES POSITION_INDEPENDENT_CODE ON)
