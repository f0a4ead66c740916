// HDF5 output behind small RAII wrappers (C API). A time series is a set of
// extendible 2-D datasets (samples x width) that grow by one row per sample and
// are flushed to disk each time, so a crash keeps everything written so far.
#pragma once

#include <hdf5.h>

#include <array>
#include <map>
#include <string>
#include <vector>

namespace lbdem {

// A scalar string attribute on an HDF5 object (file, group or dataset).
void write_string_attribute(hid_t loc, const std::string& name, const std::string& value);

class H5Series {
 public:
  explicit H5Series(const std::string& path);  // creates or truncates
  // Restart: opens an existing file; each dataset keeps its first keep_rows rows
  // (later rows, written after the checkpoint, are dropped) and grows from there.
  H5Series(const std::string& path, unsigned long long keep_rows);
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
  bool reopen_ = false;
  hsize_t keep_rows_ = 0;
};

}  // namespace lbdem

namespace lbdem {

// The particle snapshot layout shared by all lbdem HDF5 files (docs/hdf5.md):
// /particles/position (N x 3, m), /particles/quaternion (N x 4, w x y z, body axis
// 3 = symmetry axis), /particles/semi_axes (N x 2: r1, r2, m), and the box as
// attributes of /particles: box_lo, box_hi (m), periodic (3 ints).
struct ParticleSnapshot {
  std::vector<double> position, quaternion, semi_axes;  // row-major N x 3, N x 4, N x 2
  std::array<double, 3> box_lo{}, box_hi{};
  std::array<int, 3> periodic{1, 0, 1};
  std::size_t size() const { return position.size() / 3; }
};

// Writes group /particles into an open HDF5 file or location.
void write_particle_group(hid_t loc, const ParticleSnapshot& s);
// A file holding only the snapshot, written to path.tmp and renamed.
void write_particle_snapshot(const std::string& path, const ParticleSnapshot& s);
// Throws std::runtime_error naming the file and the missing or malformed dataset.
ParticleSnapshot read_particle_snapshot(const std::string& path);

}  // namespace lbdem
