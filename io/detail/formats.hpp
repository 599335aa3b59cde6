// Private: one factory per format; open_reader() and open_writer() dispatch to them (to HDF5's and
// MAT's through the HDF5 component, io/detail/hdf5_component.hpp, which holds them).
#pragma once

#include <memory>
#include <string>

#include <evdenoise/reader.hpp>
#include <evdenoise/writer.hpp>

namespace evd::detail {

std::unique_ptr<EventReader> make_text_reader(const std::string& path, Format format, const ReaderOptions&);
std::unique_ptr<EventReader> make_aedat2_reader(const std::string& path, const ReaderOptions&);
std::unique_ptr<EventReader> make_aedat3_reader(const std::string& path, const ReaderOptions&);
std::unique_ptr<EventReader> make_aedat4_reader(const std::string& path, const ReaderOptions&);
std::unique_ptr<EventReader> make_raw_reader(const std::string& path, Format format, const ReaderOptions&);
std::unique_ptr<EventReader> make_dat_reader(const std::string& path, const ReaderOptions&);
std::unique_ptr<EventReader> make_hdf5_reader(const std::string& path, const ReaderOptions&);
std::unique_ptr<EventReader> make_mat_reader(const std::string& path, const ReaderOptions&);
std::unique_ptr<EventReader> make_libcaer_reader(const std::string& path, const ReaderOptions&);

std::unique_ptr<EventWriter> make_text_writer(const std::string& path, Format format, const WriterOptions&);
std::unique_ptr<EventWriter> make_aedat2_writer(const std::string& path, const WriterOptions&);
std::unique_ptr<EventWriter> make_aedat4_writer(const std::string& path, const WriterOptions&);
std::unique_ptr<EventWriter> make_evt2_writer(const std::string& path, const WriterOptions&);
std::unique_ptr<EventWriter> make_dat_writer(const std::string& path, const WriterOptions&);
std::unique_ptr<EventWriter> make_hdf5_writer(const std::string& path, const WriterOptions&);
std::unique_ptr<EventWriter> make_mat_writer(const std::string& path, const WriterOptions&);

}  // namespace evd::detail
