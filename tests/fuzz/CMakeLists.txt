# tests/fuzz/: one libFuzzer target per reader, and one for the network stream's framing (clang only;
# configure with EVD_BUILD_FUZZERS=ON).
foreach(format text csv aedat2 aedat3 aedat4 evt2 evt3 dat hdf5 mat libcaer)
  add_executable(fuzz_${format} reader_fuzzer.cpp)
  target_compile_definitions(fuzz_${format} PRIVATE EVD_FUZZ_FORMAT=${format})
  target_compile_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${format} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(fuzz_${format} PRIVATE evdenoise_io)
  if(format MATCHES "^(hdf5|mat)$")
    # Linked rather than loaded, so that libFuzzer sees the coverage of the HDF5 component's code.
    target_link_libraries(fuzz_${format} PRIVATE evdenoise_hdf5_formats)
    target_compile_definitions(fuzz_${format} PRIVATE EVD_FUZZ_LINKS_HDF5_COMPONENT=1)
  endif()
endforeach()

add_executable(fuzz_network network_fuzzer.cpp)
target_compile_options(fuzz_network PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_network PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_network PRIVATE evdenoise_io)
