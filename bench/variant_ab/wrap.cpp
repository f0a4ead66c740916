// Entry points of one kernel variant for bench/variant_ab/harness.cpp (built into
// the variant's shared object by mkvar.sh): one AA even or odd step, no forcing.
#include "kernels/stream_collide.hpp"
using namespace lbdem;
extern "C" void v_even_d(double* f, const Shape* s, double omega) { Bgk<double> p{}; p.omega = omega; stream_collide_aa_even<double, false>(f, *s, p); }
extern "C" void v_odd_d(double* f, const Shape* s, double omega) { Bgk<double> p{}; p.omega = omega; stream_collide_aa_odd<double, false>(f, *s, p); }
extern "C" void v_even_f(float* f, const Shape* s, double omega) { Bgk<float> p{}; p.omega = float(omega); stream_collide_aa_even<float, false>(f, *s, p); }
extern "C" void v_odd_f(float* f, const Shape* s, double omega) { Bgk<float> p{}; p.omega = float(omega); stream_collide_aa_odd<float, false>(f, *s, p); }
