#include "core/io_hdf5.hpp"

#include <stdexcept>

namespace lbdem {

H5Series::H5Series(const std::string& path) {
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0) throw std::runtime_error("cannot create HDF5 file " + path);
}

H5Series::~H5Series() { close(); }

void H5Series::close() {
  for (auto& [name, s] : sets_) H5Dclose(s.id);
  sets_.clear();
  if (file_ >= 0) H5Fclose(file_);
  file_ = -1;
}

void H5Series::attribute(const std::string& name, const std::string& value) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.size() + 1);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(file_, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, type, value.c_str());
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
}

void H5Series::append(const std::string& name, const std::vector<double>& row) {
  auto it = sets_.find(name);
  if (it == sets_.end()) {
    const hsize_t w = row.size();
    hsize_t dims[2] = {0, w}, maxd[2] = {H5S_UNLIMITED, w}, chunk[2] = {256, w};
    hid_t space = H5Screate_simple(2, dims, maxd);
    hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 2, chunk);
    hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
    H5Pset_create_intermediate_group(lcpl, 1);
    hid_t d = H5Dcreate2(file_, name.c_str(), H5T_NATIVE_DOUBLE, space, lcpl, dcpl, H5P_DEFAULT);
    H5Pclose(lcpl);
    H5Pclose(dcpl);
    H5Sclose(space);
    if (d < 0) throw std::runtime_error("cannot create HDF5 dataset " + name);
    it = sets_.emplace(name, Set{d, 0, w}).first;
  }
  Set& s = it->second;
  if (row.size() != s.width) throw std::logic_error("H5Series::append: width changed for " + name);
  hsize_t newdims[2] = {s.rows + 1, s.width};
  H5Dset_extent(s.id, newdims);
  hid_t fspace = H5Dget_space(s.id);
  hsize_t start[2] = {s.rows, 0}, count[2] = {1, s.width};
  H5Sselect_hyperslab(fspace, H5S_SELECT_SET, start, nullptr, count, nullptr);
  hid_t mspace = H5Screate_simple(2, count, nullptr);
  H5Dwrite(s.id, H5T_NATIVE_DOUBLE, mspace, fspace, H5P_DEFAULT, row.data());
  H5Sclose(mspace);
  H5Sclose(fspace);
  ++s.rows;
}

void H5Series::flush() {
  if (file_ >= 0) H5Fflush(file_, H5F_SCOPE_GLOBAL);
}

}  // namespace lbdem
