// Periodic ghost layers. fill: copy interior boundary planes into the opposite
// ghost planes (before a step that reads ghosts). fold: move what a step wrote
// into ghost cells back to the periodic partner (after the AA odd step, which
// writes across the boundary). Also the future MPI seam.
#pragma once

#include "shape.hpp"

namespace lbdem {

struct Periodicity {
  bool x, y, z;
};

template <class T>
void fill_periodic_ghosts(T* f, const Shape& s, Periodicity per);
template <class T>
void fold_periodic_ghosts(T* f, const Shape& s, Periodicity per);

}  // namespace lbdem
