// Checkpoints: named 1-D arrays and text attributes in one HDF5 file, written to
// PATH.tmp and renamed, so a crash during the write keeps the previous checkpoint.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <string>
#include <vector>

#include "core/particles.hpp"
#include "kernels/shape.hpp"

namespace lbdem {

class CheckpointWriter {
 public:
  explicit CheckpointWriter(const std::string& path);  // creates PATH.tmp
  ~CheckpointWriter();
  void put(const std::string& name, const std::vector<double>& v);
  void put(const std::string& name, const std::vector<int>& v);
  void put(const std::string& name, const float* v, std::size_t n);
  void put(const std::string& name, const double* v, std::size_t n);
  void attr(const std::string& name, const std::string& value);
  void commit();  // close and rename PATH.tmp -> PATH
 private:
  std::string path_, tmp_;
  hid_t f_ = -1;
};

class CheckpointReader {
 public:
  explicit CheckpointReader(const std::string& path);  // throws naming the file
  ~CheckpointReader();
  bool has(const std::string& name) const;
  std::vector<double> doubles(const std::string& name) const;
  std::vector<int> ints(const std::string& name) const;
  void read(const std::string& name, float* v, std::size_t n) const;
  void read(const std::string& name, double* v, std::size_t n) const;
  std::string attr(const std::string& name) const;
 private:
  std::string path_;
  hid_t f_ = -1;
};

// The fluid's populations as stored (padded grid, /fluid/populations) and their
// layout (/fluid/shape: nx, ny, nz, nxv, sx, sxy, base, cells). A checkpoint
// without /fluid/shape was written by lbdem before 2026-12-19, whose rows each had
// a lead line of their own (make_shape(..., RowLayout::OwnLead)): it is read
// cell by cell into the present layout (every cell a kernel uses: x in [-1, nxv],
// y in [-1, ny], z in [-1, nz]), and so is one that records another row layout of
// the same grid (RowLayout::SharedLead, lbdem of 2026-12-19 .. 2026-12-20). A
// recorded grid other than s's stops the restart.
template <class T>
void put_populations(CheckpointWriter& w, const T* f, const Shape& s);
// Every cell a kernel uses (x in [-1, nxv], y in [-1, ny], z in [-1, nz]) of all
// populations, from src in layout a to dst in layout b (the same grid). Rows go
// in memory order, so where b's x = nxv - 1 and nxv are the next row's x = -1 and
// 0 (RowLayout::Tight) the next row's own values land there last.
template <class T>
void copy_used_cells(const T* src, const Shape& a, T* dst, const Shape& b) {
  for (int q = 0; q < d3q15::Q; ++q)
    for (int z = -1; z <= a.nz; ++z)
      for (int y = -1; y <= a.ny; ++y) {
        const T* from = src + q * a.cells + a.idx(0, y, z);
        T* to = dst + q * b.cells + b.idx(0, y, z);
        for (int x = -1; x <= a.nxv; ++x) to[x] = from[x];
      }
}
template <class T>
void read_populations(const CheckpointReader& r, T* f, const Shape& s);

// All per-particle arrays of the store, by name (for checkpoints).
void put_particles(CheckpointWriter& w, const Particles& p);
Particles get_particles(const CheckpointReader& r);

// FNV-1a hash of bytes, for the state checksum in summary.json.
std::uint64_t fnv1a(const void* data, std::size_t bytes, std::uint64_t h = 1469598103934665603ULL);

}  // namespace lbdem
