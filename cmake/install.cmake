# The installed library: libevdenoise.so and libevdenoise.a, each made of the core's objects (io,
# model, stages, pipeline; compiled once, position-independent), the public headers
# <evdenoise/*.hpp>, the shipped model, a CMake package (find_package(evdenoise) gives
# evdenoise::evdenoise, the shared library, and evdenoise::evdenoise_static) and evdenoise.pc.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(EVD_CORE_MODULES evdenoise_io evdenoise_model evdenoise_stages evdenoise_pipeline)
set(EVD_CORE_OBJECTS)
set(EVD_PUBLIC_INCLUDE_DIRS)
foreach(module io model stages pipeline)
  list(APPEND EVD_CORE_OBJECTS $<TARGET_OBJECTS:evdenoise_${module}>)
  list(APPEND EVD_PUBLIC_INCLUDE_DIRS $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/${module}/include>)
endforeach()
foreach(variant ${EVD_FORWARD_VARIANTS})  # the model's forward pass, one object per instruction set
  list(APPEND EVD_CORE_OBJECTS $<TARGET_OBJECTS:evdenoise_forward_${variant}>)
endforeach()

add_library(evdenoise_shared SHARED ${EVD_CORE_OBJECTS})
# The core's archives add nothing the objects lack; linked for their own dependencies (oneTBB,
# LZ4, Zstd, FlatBuffers, pugixml), which stay private to the shared library. The HDF5 and MAT
# formats are the HDF5 component, lib/evdenoise/libevdenoise_hdf5.so, which the core loads when a
# file needs it.
target_link_libraries(evdenoise_shared PRIVATE ${EVD_CORE_MODULES})
target_include_directories(evdenoise_shared INTERFACE ${EVD_PUBLIC_INCLUDE_DIRS} $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(evdenoise_shared INTERFACE cxx_std_20)
set_target_properties(evdenoise_shared PROPERTIES OUTPUT_NAME evdenoise EXPORT_NAME evdenoise
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR}.${PROJECT_VERSION_MINOR})

add_library(evdenoise_static STATIC ${EVD_CORE_OBJECTS})
# A static library's users link its dependencies themselves: the package finds the ones with a
# CMake package and names the others by the files this build linked.
target_link_libraries(evdenoise_static INTERFACE TBB::tbb spdlog::spdlog pugixml::pugixml zstd::libzstd_shared
  flatbuffers::flatbuffers ${LZ4_LINK_LIBRARIES} ${CMAKE_DL_LIBS})
target_include_directories(evdenoise_static INTERFACE ${EVD_PUBLIC_INCLUDE_DIRS} $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(evdenoise_static INTERFACE cxx_std_20)
set_target_properties(evdenoise_static PROPERTIES OUTPUT_NAME evdenoise EXPORT_NAME evdenoise_static)

install(TARGETS evdenoise_shared evdenoise_static EXPORT evdenoiseTargets
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS evdenoise_hdf5 LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/evdenoise)
foreach(module io model stages pipeline)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${module}/include/evdenoise DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
endforeach()
install(FILES ${PROJECT_SOURCE_DIR}/data/models/default.safetensors ${PROJECT_SOURCE_DIR}/data/models/README.md
  DESTINATION ${CMAKE_INSTALL_DATADIR}/evdenoise/models)
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/evdenoise)

set(EVD_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/evdenoise)
install(EXPORT evdenoiseTargets NAMESPACE evdenoise:: DESTINATION ${EVD_CMAKE_DIR})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/evdenoiseConfig.cmake.in
  ${PROJECT_BINARY_DIR}/evdenoiseConfig.cmake INSTALL_DESTINATION ${EVD_CMAKE_DIR} PATH_VARS CMAKE_INSTALL_DATADIR CMAKE_INSTALL_LIBDIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/evdenoiseConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/evdenoiseConfig.cmake ${PROJECT_BINARY_DIR}/evdenoiseConfigVersion.cmake
  DESTINATION ${EVD_CMAKE_DIR})

# The prefix relative to the .pc file, so that `cmake --install --prefix` anywhere gives a right one.
file(RELATIVE_PATH EVD_PC_TO_PREFIX /prefix/${CMAKE_INSTALL_LIBDIR}/pkgconfig /prefix)
configure_file(${PROJECT_SOURCE_DIR}/cmake/evdenoise.pc.in ${PROJECT_BINARY_DIR}/evdenoise.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/evdenoise.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)
