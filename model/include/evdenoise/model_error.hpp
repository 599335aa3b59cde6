// The one error of the model's files: a model that cannot be used (truncated, bad JSON, a tensor
// of the wrong shape or dtype, metadata it does not understand). The message names the file and
// what is wrong with it.
#pragma once

#include <stdexcept>

namespace evd {

class ModelError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace evd
