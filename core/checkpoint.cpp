#include "core/checkpoint.hpp"

#include "core/io_hdf5.hpp"

#include <cstdio>
#include <stdexcept>

namespace lbdem {

namespace {

void write_1d(hid_t f, const std::string& name, hid_t type, const void* data, std::size_t n) {
  hsize_t dims[1] = {n};
  hid_t space = H5Screate_simple(1, dims, nullptr);
  hid_t lcpl = H5Pcreate(H5P_LINK_CREATE);
  H5Pset_create_intermediate_group(lcpl, 1);
  hid_t d = H5Dcreate2(f, name.c_str(), type, space, lcpl, H5P_DEFAULT, H5P_DEFAULT);
  H5Pclose(lcpl);
  if (d < 0) {
    H5Sclose(space);
    throw std::runtime_error("checkpoint: cannot create dataset " + name);
  }
  if (n) H5Dwrite(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  H5Dclose(d);
  H5Sclose(space);
}

std::size_t length(hid_t f, const std::string& path, const std::string& name, hid_t& d) {
  if (H5Lexists(f, name.c_str(), H5P_DEFAULT) <= 0)
    throw std::runtime_error(path + ": checkpoint lacks " + name);
  d = H5Dopen2(f, name.c_str(), H5P_DEFAULT);
  hid_t space = H5Dget_space(d);
  hsize_t dims[1] = {0};
  H5Sget_simple_extent_dims(space, dims, nullptr);
  H5Sclose(space);
  return std::size_t(dims[0]);
}

}  // namespace

CheckpointWriter::CheckpointWriter(const std::string& path) : path_(path), tmp_(path + ".tmp") {
  f_ = H5Fcreate(tmp_.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f_ < 0) throw std::runtime_error("cannot create checkpoint " + tmp_);
}
CheckpointWriter::~CheckpointWriter() {
  if (f_ >= 0) H5Fclose(f_);
}
void CheckpointWriter::put(const std::string& n, const std::vector<double>& v) { write_1d(f_, n, H5T_NATIVE_DOUBLE, v.data(), v.size()); }
void CheckpointWriter::put(const std::string& n, const std::vector<int>& v) { write_1d(f_, n, H5T_NATIVE_INT, v.data(), v.size()); }
void CheckpointWriter::put(const std::string& n, const float* v, std::size_t k) { write_1d(f_, n, H5T_NATIVE_FLOAT, v, k); }
void CheckpointWriter::put(const std::string& n, const double* v, std::size_t k) { write_1d(f_, n, H5T_NATIVE_DOUBLE, v, k); }
void CheckpointWriter::attr(const std::string& name, const std::string& value) {
  write_string_attribute(f_, name, value);
}
void CheckpointWriter::commit() {
  H5Fclose(f_);
  f_ = -1;
  if (std::rename(tmp_.c_str(), path_.c_str()) != 0) throw std::runtime_error("cannot rename " + tmp_);
}

CheckpointReader::CheckpointReader(const std::string& path) : path_(path) {
  H5E_auto2_t fn;
  void* data;
  H5Eget_auto2(H5E_DEFAULT, &fn, &data);
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  f_ = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  H5Eset_auto2(H5E_DEFAULT, fn, data);
  if (f_ < 0) throw std::runtime_error("cannot open checkpoint " + path);
}
CheckpointReader::~CheckpointReader() {
  if (f_ >= 0) H5Fclose(f_);
}
bool CheckpointReader::has(const std::string& name) const { return H5Lexists(f_, name.c_str(), H5P_DEFAULT) > 0; }
std::vector<double> CheckpointReader::doubles(const std::string& name) const {
  hid_t d;
  std::vector<double> v(length(f_, path_, name, d));
  if (!v.empty()) H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  return v;
}
std::vector<int> CheckpointReader::ints(const std::string& name) const {
  hid_t d;
  std::vector<int> v(length(f_, path_, name, d));
  if (!v.empty()) H5Dread(d, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  return v;
}
template <class T>
static void read_exact(hid_t f, const std::string& path, const std::string& name, T* v, std::size_t n, hid_t type) {
  hid_t d;
  const std::size_t len = length(f, path, name, d);
  if (len != n) {
    H5Dclose(d);
    throw std::runtime_error(path + ": " + name + " has " + std::to_string(len) + " values, expected " +
                             std::to_string(n) + " (a different grid or precision?)");
  }
  if (n) H5Dread(d, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v);
  H5Dclose(d);
}
void CheckpointReader::read(const std::string& n, float* v, std::size_t k) const { read_exact(f_, path_, n, v, k, H5T_NATIVE_FLOAT); }
void CheckpointReader::read(const std::string& n, double* v, std::size_t k) const { read_exact(f_, path_, n, v, k, H5T_NATIVE_DOUBLE); }
namespace {
std::vector<double> shape_record(const Shape& s) {
  return {double(s.nx), double(s.ny), double(s.nz), double(s.nxv), double(s.sx), double(s.sxy), double(s.base),
          double(s.cells)};
}
}  // namespace

template <class T>
void put_populations(CheckpointWriter& w, const T* f, const Shape& s) {
  w.put("/fluid/shape", shape_record(s));
  w.put("/fluid/populations", f, std::size_t(s.size()));
}

template <class T>
void read_populations(const CheckpointReader& r, T* f, const Shape& s) {
  if (r.has("/fluid/shape")) {
    const std::vector<double> got = r.doubles("/fluid/shape"), want = shape_record(s);
    if (got == want) {
      r.read("/fluid/populations", f, std::size_t(s.size()));
      return;
    }
    auto text = [](const std::vector<double>& v) {
      if (v.size() != 8) return std::string("a record of ") + std::to_string(v.size()) + " values";
      return std::to_string(long(v[0])) + "x" + std::to_string(long(v[1])) + "x" + std::to_string(long(v[2])) +
             " cells, row stride " + std::to_string(long(v[4])) + ", population stride " + std::to_string(long(v[7]));
    };
    // Another row layout of the same grid (an earlier lbdem: RowLayout in
    // kernels/shape.hpp) is read cell by cell; anything else stops the restart.
    const long align = 64 / long(sizeof(T));
    bool same_grid = got.size() == 8;
    Shape o{};
    if (same_grid) {
      o.nx = int(got[0]); o.ny = int(got[1]); o.nz = int(got[2]); o.nxv = int(got[3]);
      o.sx = long(got[4]); o.sxy = long(got[5]); o.base = long(got[6]); o.cells = long(got[7]);
      same_grid = o.nx == s.nx && o.ny == s.ny && o.nz == s.nz && o.nxv == s.nxv && o.sx % align == 0 &&
                  o.sx >= long(o.nx) + 2 && o.sx >= o.nxv && o.sxy == o.sx * (o.ny + 2) && o.base == align + o.sx + o.sxy &&
                  o.idx(o.nxv, o.ny, o.nz) < o.cells;
    }
    if (!same_grid)
      throw std::runtime_error("checkpoint: /fluid/shape is " + text(got) + "; this scene and build need " +
                               text(want) + " (another grid, or another version of lbdem)");
    std::vector<T> old(std::size_t(o.size()));
    r.read("/fluid/populations", old.data(), old.size());  // stops on another precision
    copy_used_cells(old.data(), o, f, s);
    return;
  }
  const Shape o = make_shape(s.nx, s.ny, s.nz, int(64 / sizeof(T)), -1, RowLayout::OwnLead);
  std::vector<T> old(std::size_t(o.size()));
  r.read("/fluid/populations", old.data(), old.size());  // stops on another grid or precision
  copy_used_cells(old.data(), o, f, s);
}
template void put_populations<float>(CheckpointWriter&, const float*, const Shape&);
template void put_populations<double>(CheckpointWriter&, const double*, const Shape&);
template void read_populations<float>(const CheckpointReader&, float*, const Shape&);
template void read_populations<double>(const CheckpointReader&, double*, const Shape&);

std::string CheckpointReader::attr(const std::string& name) const {
  if (H5Aexists(f_, name.c_str()) <= 0) throw std::runtime_error(path_ + ": checkpoint lacks attribute " + name);
  hid_t a = H5Aopen(f_, name.c_str(), H5P_DEFAULT);
  hid_t type = H5Aget_type(a);
  std::string s(H5Tget_size(type), '\0');
  H5Aread(a, type, s.data());
  H5Tclose(type);
  H5Aclose(a);
  while (!s.empty() && s.back() == '\0') s.pop_back();
  return s;
}

namespace {
template <class P>
auto particle_arrays(P& p) {
  return std::vector<std::pair<const char*, decltype(&p.x)>>{
      {"x", &p.x}, {"y", &p.y}, {"z", &p.z}, {"qw", &p.qw}, {"qx", &p.qx}, {"qy", &p.qy}, {"qz", &p.qz},
      {"vx", &p.vx}, {"vy", &p.vy}, {"vz", &p.vz}, {"wx", &p.wx}, {"wy", &p.wy}, {"wz", &p.wz},
      {"r1", &p.r1}, {"r2", &p.r2}, {"mass", &p.mass}, {"I1", &p.I1}, {"I3", &p.I3},
      {"fx", &p.fx}, {"fy", &p.fy}, {"fz", &p.fz}, {"tx", &p.tx}, {"ty", &p.ty}, {"tz", &p.tz},
      {"ext_fx", &p.ext_fx}, {"ext_fy", &p.ext_fy}, {"ext_fz", &p.ext_fz},
      {"ext_tx", &p.ext_tx}, {"ext_ty", &p.ext_ty}, {"ext_tz", &p.ext_tz},
      {"cfx", &p.cfx}, {"cfy", &p.cfy}, {"cfz", &p.cfz}, {"ctx", &p.ctx}, {"cty", &p.cty}, {"ctz", &p.ctz}};
}
}  // namespace

void put_particles(CheckpointWriter& w, const Particles& p) {
  for (const auto& [name, v] : particle_arrays(p)) w.put(std::string("/particles/") + name, *v);
  std::vector<double> s;
  for (const auto& a : p.stresslet) s.insert(s.end(), a.begin(), a.end());
  w.put("/particles/stresslet", s);
  w.put("/particles/motion", p.motion);
}

Particles get_particles(const CheckpointReader& r) {
  Particles p;
  for (const auto& [name, v] : particle_arrays(p)) *v = r.doubles(std::string("/particles/") + name);
  const std::vector<double> s = r.doubles("/particles/stresslet");
  p.stresslet.assign(s.size() / 9, {});
  for (std::size_t i = 0; i < p.stresslet.size(); ++i)
    for (int k = 0; k < 9; ++k) p.stresslet[i][k] = s[9 * i + k];
  p.motion = r.ints("/particles/motion");
  for (const auto& [name, v] : particle_arrays(p))
    if (v->size() != p.motion.size())
      throw std::runtime_error(std::string("checkpoint: particle array ") + name + " has the wrong length");
  return p;
}

std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h) {
  const unsigned char* c = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) {
    h ^= c[i];
    h *= 1099511628211ULL;
  }
  return h;
}

}  // namespace lbdem
