// Session 34: instantiates the ceilings as they were before c90ed0c, to count their
// loads and stores (objdump; README.md).
#include "kernels/shape.hpp"
#include "ceiling_old.hpp"  // see README.md
template void lbdem::oldbench::ceiling_in_place<double>(double*, long, long);
template void lbdem::oldbench::ceiling_in_place<float>(float*, long, long);
template void lbdem::oldbench::ceiling_in_place_prefetch<double>(double*, long, long);
template void lbdem::oldbench::ceiling_in_place_prefetch<float>(float*, long, long);
template void lbdem::oldbench::ceiling_aa_pattern<double>(double*, const lbdem::Shape&);
template void lbdem::oldbench::ceiling_aa_pattern<float>(float*, const lbdem::Shape&);
