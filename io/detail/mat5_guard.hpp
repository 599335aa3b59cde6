// Private: a bounded walk over a MAT v5 file's element headers, run before libmatio sees the
// file. libmatio allocates whatever sizes a header declares; this walk refuses declared sizes
// that the file's (decompressed) bytes cannot hold, so corrupt files fail cleanly instead of
// exhausting memory.
#pragma once

#include <string>

namespace evd::detail {

// Throws FormatError (naming the byte offset of the bad element) when a declared size or shape
// is impossible, and for files that are neither MAT v5 nor v7.3. Checks nothing further in v7.3
// files, which are HDF5.
void check_mat5_sizes(const std::string& path);

}  // namespace evd::detail
