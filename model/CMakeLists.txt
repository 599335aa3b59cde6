# model/: the GNN-Transformer (Eigen) and its safetensors weights.
add_library(evdenoise_model STATIC safetensors.cpp gnn_transformer.cpp forward_dispatch.cpp noise_calibration.cpp operating_point.cpp stream_inputs.cpp metadata.cpp)
target_include_directories(evdenoise_model PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}> $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
target_link_libraries(evdenoise_model PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
# -fno-math-errno lets sqrt vectorise; no other fast-math: results must stay reproducible.
target_compile_options(evdenoise_model PRIVATE -fno-math-errno)
# GCC 12 reports false -W(maybe-)uninitialized inside its own avx512fintrin.h when Eigen's
# AVX-512 kernels are inlined (GCC bug 105593); stages/kogtl.cpp (Eigen's Umeyama) is the other place.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(evdenoise_model PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
endif()
set_target_properties(evdenoise_model PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The forward pass, once per x86-64 level, each copy in a namespace of its own and with Eigen's
# renamed to match (forward_pass.hpp says why); forward_dispatch.cpp runs the widest the CPU has.
# EVD_FORWARD_VARIANTS (the top level's) lists them.
set(EVD_FORWARD_MARCH_baseline x86-64)
if(EVD_SANITIZE)
  # The sanitizer builds run where they are built, with one copy: this CPU's, the same code as the
  # widest copy. At x86-64 each 16-lane operation is four SSE ones, and ASan then took more than
  # half an hour to compile it, against about twenty minutes for this.
  set(EVD_FORWARD_MARCH_baseline native)
endif()
set(EVD_FORWARD_MARCH_avx2 x86-64-v3)
set(EVD_FORWARD_MARCH_avx512 x86-64-v4)
foreach(variant ${EVD_FORWARD_VARIANTS})
  add_library(evdenoise_forward_${variant} OBJECT forward_pass.cpp)
  target_compile_definitions(evdenoise_forward_${variant} PRIVATE EVD_FORWARD_NS=forward_${variant} Eigen=Eigen_${variant})
  # After the project's -march, which it overrides for this copy.
  target_compile_options(evdenoise_forward_${variant} PRIVATE -march=${EVD_FORWARD_MARCH_${variant}} -mtune=generic -fno-math-errno)
  # Optimised in every build type: unoptimised, the copy emits its own out-of-line std:: helpers
  # (vector::data, fill_n...), which the linker would share with everyone.
  target_compile_options(evdenoise_forward_${variant} PRIVATE $<$<CONFIG:Debug>:-O2>)
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(evdenoise_forward_${variant} PRIVATE -Wno-maybe-uninitialized -Wno-uninitialized)
  endif()
  target_include_directories(evdenoise_forward_${variant} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_libraries(evdenoise_forward_${variant} PRIVATE Eigen3::Eigen)
  set_target_properties(evdenoise_forward_${variant} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_sources(evdenoise_model PRIVATE $<TARGET_OBJECTS:evdenoise_forward_${variant}>)
  string(TOUPPER ${variant} VARIANT)
  target_compile_definitions(evdenoise_model PRIVATE EVD_FORWARD_${VARIANT}=1)
endforeach()

# The libtorch twin of the model, for training and as the Eigen model's oracle (optional).
if(Torch_FOUND)
  add_library(evdenoise_training STATIC training/torch_model.cpp training/trainer.cpp)
  target_include_directories(evdenoise_training PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>)
  target_link_libraries(evdenoise_training PUBLIC evdenoise_model evdenoise_io_lab ${TORCH_LIBRARIES})
  target_compile_definitions(evdenoise_training PUBLIC EVD_HAVE_TORCH=1)
endif()
