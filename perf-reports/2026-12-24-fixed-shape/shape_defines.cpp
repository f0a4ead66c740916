#include "kernels/shape.hpp"
#include <cstdio>
int main() { auto s = lbdem::make_shape(296, 4, 4, 8); std::printf("-DNXV_NX=%d -DNXV_NY=%d -DNXV_NZ=%d -DNXV_NXV=%d -DNXV_SX=%ld -DNXV_SXY=%ld -DNXV_BASE=%ld -DNXV_CELLS=%ld\n", s.nx, s.ny, s.nz, s.nxv, s.sx, s.sxy, s.base, s.cells); }
