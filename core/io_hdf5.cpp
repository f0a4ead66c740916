#include "core/io_hdf5.hpp"

#include <algorithm>
#include <cstdio>
#include <stdexcept>

namespace lbdem {

H5Series::H5Series(const std::string& path) {
  file_ = H5Fcreate(path.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file_ < 0) throw std::runtime_error("cannot create HDF5 file " + path);
}

H5Series::H5Series(const std::string& path, unsigned long long keep_rows) : reopen_(true), keep_rows_(keep_rows) {
  file_ = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  if (file_ < 0) throw std::runtime_error("cannot reopen HDF5 file " + path + " for appending");
}

H5Series::~H5Series() { close(); }

namespace {
bool link_exists(hid_t f, const std::string& path) {  // every component of an absolute path
  std::size_t pos = 0;
  while ((pos = path.find('/', pos + 1)) != std::string::npos)
    if (H5Lexists(f, path.substr(0, pos).c_str(), H5P_DEFAULT) <= 0) return false;
  return H5Lexists(f, path.c_str(), H5P_DEFAULT) > 0;
}
}  // namespace

void H5Series::close() {
  for (auto& [name, s] : sets_) H5Dclose(s.id);
  sets_.clear();
  if (file_ >= 0) H5Fclose(file_);
  file_ = -1;
}

void write_string_attribute(hid_t loc, const std::string& name, const std::string& value) {
  hid_t type = H5Tcopy(H5T_C_S1);
  H5Tset_size(type, value.size() + 1);
  hid_t space = H5Screate(H5S_SCALAR);
  hid_t a = H5Acreate2(loc, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, type, value.c_str());
  H5Aclose(a);
  H5Sclose(space);
  H5Tclose(type);
}

void H5Series::attribute(const std::string& name, const std::string& value) {
  write_string_attribute(file_, name, value);
}

void H5Series::append(const std::string& name, const std::vector<double>& row) {
  auto it = sets_.find(name);
  if (it == sets_.end() && reopen_ && link_exists(file_, name)) {
    hid_t d = H5Dopen2(file_, name.c_str(), H5P_DEFAULT);
    hid_t space = H5Dget_space(d);
    hsize_t dims[2] = {0, 0};
    H5Sget_simple_extent_dims(space, dims, nullptr);
    H5Sclose(space);
    if (dims[1] != row.size()) throw std::runtime_error("H5Series: width of " + name + " changed on restart");
    const hsize_t keep = std::min<hsize_t>(dims[0], keep_rows_);
    hsize_t nd[2] = {keep, dims[1]};
    H5Dset_extent(d, nd);
    it = sets_.emplace(name, Set{d, keep, dims[1]}).first;
  }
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

namespace lbdem {

namespace {

void write_matrix(hid_t loc, const char* name, const std::vector<double>& v, hsize_t cols) {
  hsize_t dims[2] = {v.size() / cols, cols};
  hid_t space = H5Screate_simple(2, dims, nullptr);
  hid_t d = H5Dcreate2(loc, name, H5T_NATIVE_DOUBLE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (d < 0) throw std::runtime_error(std::string("cannot create HDF5 dataset ") + name);
  if (!v.empty()) H5Dwrite(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  H5Sclose(space);
}

template <class T>
void write_attr3(hid_t loc, const char* name, const std::array<T, 3>& v, hid_t type) {
  hsize_t n = 3;
  hid_t space = H5Screate_simple(1, &n, nullptr);
  hid_t a = H5Acreate2(loc, name, type, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(a, type, v.data());
  H5Aclose(a);
  H5Sclose(space);
}

std::vector<double> read_matrix(hid_t loc, const std::string& path, const char* name, hsize_t cols) {
  if (H5Lexists(loc, name, H5P_DEFAULT) <= 0)
    throw std::runtime_error(path + ": missing dataset /particles/" + name);
  hid_t d = H5Dopen2(loc, name, H5P_DEFAULT);
  hid_t space = H5Dget_space(d);
  hsize_t dims[2] = {0, 0};
  const int rank = H5Sget_simple_extent_dims(space, dims, nullptr);
  H5Sclose(space);
  if (rank != 2 || dims[1] != cols) {
    H5Dclose(d);
    throw std::runtime_error(path + ": /particles/" + name + " must be N x " + std::to_string(cols));
  }
  std::vector<double> v(dims[0] * cols);
  if (!v.empty()) H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  return v;
}

template <class T>
std::array<T, 3> read_attr3(hid_t loc, const std::string& path, const char* name, hid_t type) {
  if (H5Aexists(loc, name) <= 0) throw std::runtime_error(path + ": missing attribute /particles@" + name);
  std::array<T, 3> v{};
  hid_t a = H5Aopen(loc, name, H5P_DEFAULT);
  H5Aread(a, type, v.data());
  H5Aclose(a);
  return v;
}

}  // namespace

void write_particle_group(hid_t loc, const ParticleSnapshot& s) {
  hid_t g = H5Gcreate2(loc, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (g < 0) throw std::runtime_error("cannot create HDF5 group /particles");
  write_matrix(g, "position", s.position, 3);
  write_matrix(g, "quaternion", s.quaternion, 4);
  write_matrix(g, "semi_axes", s.semi_axes, 2);
  write_attr3(g, "box_lo", s.box_lo, H5T_NATIVE_DOUBLE);
  write_attr3(g, "box_hi", s.box_hi, H5T_NATIVE_DOUBLE);
  write_attr3(g, "periodic", s.periodic, H5T_NATIVE_INT);
  H5Gclose(g);
}

void write_particle_snapshot(const std::string& path, const ParticleSnapshot& s) {
  const std::string tmp = path + ".tmp";
  hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("cannot create HDF5 file " + tmp);
  write_particle_group(f, s);
  H5Fclose(f);
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot rename " + tmp);
}

ParticleSnapshot read_particle_snapshot(const std::string& path) {
  H5E_auto2_t fn;
  void* data;
  H5Eget_auto2(H5E_DEFAULT, &fn, &data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  H5Eset_auto2(H5E_DEFAULT, fn, data);
  if (f < 0) throw std::runtime_error("cannot open HDF5 file " + path);
  ParticleSnapshot s;
  try {
    if (H5Lexists(f, "particles", H5P_DEFAULT) <= 0) throw std::runtime_error(path + ": missing group /particles");
    hid_t g = H5Gopen2(f, "particles", H5P_DEFAULT);
    try {
      s.position = read_matrix(g, path, "position", 3);
      s.quaternion = read_matrix(g, path, "quaternion", 4);
      s.semi_axes = read_matrix(g, path, "semi_axes", 2);
      s.box_lo = read_attr3<double>(g, path, "box_lo", H5T_NATIVE_DOUBLE);
      s.box_hi = read_attr3<double>(g, path, "box_hi", H5T_NATIVE_DOUBLE);
      s.periodic = read_attr3<int>(g, path, "periodic", H5T_NATIVE_INT);
    } catch (...) {
      H5Gclose(g);
      throw;
    }
    H5Gclose(g);
  } catch (...) {
    H5Fclose(f);
    throw;
  }
  H5Fclose(f);
  const std::size_t n = s.size();
  if (s.quaternion.size() != 4 * n || s.semi_axes.size() != 2 * n)
    throw std::runtime_error(path + ": /particles datasets disagree on the particle count");
  return s;
}

}  // namespace lbdem
