// HDF5 output behind small RAII wrappers (C API). A time series is a set of
// extendible 2-D datasets (samples x width) that grow by one row per sample and
// are flushed to disk each time, so a crash keeps everything written so far.
#pragma once

#include <hdf5.h>

#include <map>
#include <string>
#include <vector>

namespace lbdem {

class H5Series {
 public:
  explicit H5Series(const std::string& path);  // creates or truncates
  ~H5Series();
  H5Series(const H5Series&) = delete;
  H5Series& operator=(const H5Series&) = delete;

  void attribute(const std::string& name, const std::string& value);  // on the root group
  void append(const std::string& dataset, const std::vector<double>& row);
  void flush();
  void close();

 private:
  struct Set { hid_t id; hsize_t rows, width; };
  hid_t file_ = -1;
  std::map<std::string, Set> sets_;
};

}  // namespace lbdem
