#include "core/io_xdmf.hpp"

#include <fmt/format.h>
#include <hdf5.h>

#include <algorithm>
#include <filesystem>
#include <stdexcept>

#include "core/channel_run.hpp"

namespace lbdem {

namespace fs = std::filesystem;

namespace {
void put(hid_t f, const char* name, const std::vector<float>& v, std::vector<hsize_t> dims) {
  hid_t space = H5Screate_simple(int(dims.size()), dims.data(), nullptr);
  hid_t d = H5Dcreate2(f, name, H5T_NATIVE_FLOAT, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  if (d < 0) throw std::runtime_error(std::string("cannot create dataset ") + name);
  if (!v.empty()) H5Dwrite(d, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Dclose(d);
  H5Sclose(space);
}
}  // namespace

XdmfSeries::XdmfSeries(std::string outdir, int nx, int ny, int nz, double dx, long t0, double dt,
                       double shear_rate, std::size_t particles)
    : dir_(std::move(outdir)), nx_(nx), ny_(ny), nz_(nz), dx_(dx) {
  const fs::path fd = fs::path(dir_) / "fields";
  fs::create_directories(fd);
  if (t0 > 0) {
    std::vector<long> steps;
    for (const auto& e : fs::directory_iterator(fd)) {
      const std::string n = e.path().filename().string();
      if (n.size() == 18 && n.rfind("snap_", 0) == 0 && n.substr(15) == ".h5") {
        const long st = std::stol(n.substr(5, 10));
        if (st <= t0) steps.push_back(st);
      }
    }
    std::sort(steps.begin(), steps.end());
    for (long st : steps)
      snaps_.push_back({fmt::format("fields/snap_{:010d}.h5", st), st * dt, st * shear_rate, particles});
  }
}

void XdmfSeries::write(long step, double time_s, double strain, const double* rho, const double* const u[3], const int* solid,
                       double vel_scale, const Particles& p) {
  const std::string name = fmt::format("fields/snap_{:010d}.h5", step);
  const std::string path = (fs::path(dir_) / name).string(), tmp = path + ".tmp";
  hid_t f = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("cannot create " + tmp);
  const std::size_t n = std::size_t(nx_) * ny_ * nz_;
  const hsize_t Z = nz_, Y = ny_, X = nx_;
  std::vector<float> a(n), v(3 * n), s(n);
  for (std::size_t i = 0; i < n; ++i) {
    a[i] = float(rho[i]);
    for (int d = 0; d < 3; ++d) v[3 * i + d] = float(u[d][i] * vel_scale);
    s[i] = solid && solid[i] >= 0 ? 1.0f : 0.0f;
  }
  put(f, "rho", a, {Z, Y, X});
  put(f, "velocity", v, {Z, Y, X, 3});
  put(f, "solid", s, {Z, Y, X});
  const std::size_t np = p.size();
  std::vector<float> pos(3 * np), axis(3 * np), quat(4 * np), axes(2 * np), tens(9 * np);
  for (std::size_t i = 0; i < np; ++i) {
    const Eigen::Vector3d nrm = p.axis(i);
    const Eigen::Matrix3d R = p.orientation(i).toRotationMatrix();
    const Eigen::Matrix3d T = R * Eigen::Vector3d(p.r1[i], p.r1[i], p.r2[i]).asDiagonal() * R.transpose() * dx_;
    for (int d = 0; d < 3; ++d) {
      pos[3 * i + d] = float(p.position(i)[d] * dx_);
      axis[3 * i + d] = float(nrm[d]);
    }
    quat[4 * i] = float(p.qw[i]); quat[4 * i + 1] = float(p.qx[i]);
    quat[4 * i + 2] = float(p.qy[i]); quat[4 * i + 3] = float(p.qz[i]);
    axes[2 * i] = float(p.r1[i] * dx_); axes[2 * i + 1] = float(p.r2[i] * dx_);
    for (int k = 0; k < 9; ++k) tens[9 * i + k] = float(T(k / 3, k % 3));
  }
  const hsize_t N = np;
  put(f, "particle_position", pos, {N, 3});
  put(f, "particle_axis", axis, {N, 3});
  put(f, "particle_quaternion", quat, {N, 4});
  put(f, "particle_semi_axes", axes, {N, 2});
  put(f, "particle_shape_tensor", tens, {N, 9});
  H5Fclose(f);
  fs::rename(tmp, path);
  snaps_.push_back({name, time_s, strain, np});
  write_index();
}

void XdmfSeries::write_index() const {
  std::string x = "<?xml version=\"1.0\" ?>\n<Xdmf Version=\"3.0\">\n<Domain>\n"
                  "<Grid Name=\"series\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (const Snap& s : snaps_) {
    const std::string dims = fmt::format("{} {} {}", nz_, ny_, nx_);
    x += fmt::format("<Grid Name=\"t\" GridType=\"Collection\" CollectionType=\"Spatial\">\n<Time Value=\"{:.9g}\"/>\n", s.time);
    x += fmt::format("<Information Name=\"strain\" Value=\"{:.6g}\"/>\n", s.strain);
    x += "<Grid Name=\"fluid\" GridType=\"Uniform\">\n";
    x += fmt::format("<Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"{}\"/>\n", dims);
    x += "<Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n";
    x += fmt::format("<DataItem Dimensions=\"3\" Format=\"XML\">{:.9g} {:.9g} {:.9g}</DataItem>\n", 0.5 * dx_, 0.5 * dx_, 0.5 * dx_);
    x += fmt::format("<DataItem Dimensions=\"3\" Format=\"XML\">{:.9g} {:.9g} {:.9g}</DataItem>\n</Geometry>\n", dx_, dx_, dx_);
    for (const char* a : {"rho", "solid"})
      x += fmt::format("<Attribute Name=\"{0}\" AttributeType=\"Scalar\" Center=\"Node\"><DataItem Dimensions=\"{1}\" "
                       "NumberType=\"Float\" Precision=\"4\" Format=\"HDF\">{2}:/{0}</DataItem></Attribute>\n", a, dims, s.file);
    x += fmt::format("<Attribute Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\"><DataItem Dimensions=\"{} 3\" "
                     "NumberType=\"Float\" Precision=\"4\" Format=\"HDF\">{}:/velocity</DataItem></Attribute>\n</Grid>\n", dims, s.file);
    x += "<Grid Name=\"particles\" GridType=\"Uniform\">\n";
    x += fmt::format("<Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\"/>\n", s.np);
    x += fmt::format("<Geometry GeometryType=\"XYZ\"><DataItem Dimensions=\"{} 3\" NumberType=\"Float\" Precision=\"4\" "
                     "Format=\"HDF\">{}:/particle_position</DataItem></Geometry>\n", s.np, s.file);
    const struct { const char* name; const char* type; int w; } attrs[] = {
        {"axis", "Vector", 3}, {"quaternion", "Matrix", 4}, {"semi_axes", "Matrix", 2}, {"shape_tensor", "Tensor", 9}};
    for (const auto& a : attrs)
      x += fmt::format("<Attribute Name=\"{0}\" AttributeType=\"{1}\" Center=\"Node\"><DataItem Dimensions=\"{2} {3}\" "
                       "NumberType=\"Float\" Precision=\"4\" Format=\"HDF\">{4}:/particle_{0}</DataItem></Attribute>\n",
                       a.name, a.type, s.np, a.w, s.file);
    x += "</Grid>\n</Grid>\n";
  }
  x += "</Grid>\n</Domain>\n</Xdmf>\n";
  write_file_atomic((fs::path(dir_) / "fields.xmf").string(), x);
}

}  // namespace lbdem
