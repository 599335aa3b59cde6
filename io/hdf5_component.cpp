// The entry point of libevdenoise_hdf5.so, the HDF5 and MAT formats (io/detail/hdf5_component.hpp).
#include "io/detail/formats.hpp"
#include "io/detail/hdf5_component.hpp"

extern "C" __attribute__((visibility("default"))) const evd::detail::Hdf5Component* evd_hdf5_component() {
  static const evd::detail::Hdf5Component component{evd::detail::make_hdf5_reader, evd::detail::make_hdf5_writer, evd::detail::make_mat_reader,
                                                    evd::detail::make_mat_writer};
  return &component;
}
