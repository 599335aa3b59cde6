// Private: the HDF5 and MAT formats are a component of their own, libevdenoise_hdf5.so, that the
// core loads the first time a file needs it. A program that never meets such a file does not load
// libhdf5, matio and the thirty libraries they bring (curl, Kerberos, LDAP...), which would
// otherwise be most of its start-up time.
#pragma once

#include <memory>
#include <string>

#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>

namespace evd::detail {

struct Hdf5Component {
  std::unique_ptr<EventReader> (*hdf5_reader)(const std::string& path, const ReaderOptions&);
  std::unique_ptr<EventWriter> (*hdf5_writer)(const std::string& path, const WriterOptions&);
  std::unique_ptr<EventReader> (*mat_reader)(const std::string& path, const ReaderOptions&);
  std::unique_ptr<EventWriter> (*mat_writer)(const std::string& path, const WriterOptions&);
};

// The component, loaded once per process from PREFIX/lib/evdenoise/ of the binary holding the
// core, this build tree or this build's install prefix; the environment variable
// EVDENOISE_HDF5_COMPONENT names the file instead. Throws FormatError naming `path` (the file that
// needs it) and every place looked in when it is not there.
const Hdf5Component& hdf5_component(const std::string& path);

// For a program that links the component's code itself (the fuzzers): nothing is loaded then.
void use_linked_hdf5_component(const Hdf5Component& component);

// The file name of the component and the one symbol it exports.
inline constexpr const char* kHdf5ComponentFile = "libevdenoise_hdf5.so";
inline constexpr const char* kHdf5ComponentSymbol = "evd_hdf5_component";

}  // namespace evd::detail

extern "C" const evd::detail::Hdf5Component* evd_hdf5_component();
