// Bounce-back on particle links (fluid cell -> covered cell) with the particle's
// surface velocity u_b = U + Omega x (x_b - X) at the link midpoint x_b = x_f + c_i/2.
// Links are stored per boundary cell: one entry per (fluid cell, particle) with
// a bit mask of the directions that point into that particle. The momentum
// exchange of an entry's links is summed in the entry (force, torque, stresslet)
// into the entry's slot: a slot is the entries of one particle in one row (and
// one pass class, below), contiguous and in x order, summed in one run (the lever
// arm and surface velocity change linearly along the row), so every per-particle
// sum has a fixed order whatever the thread count; slots are summed per particle after.
#pragma once

#include "bounce_link.hpp"
#include "shape.hpp"

namespace lbdem {

// Entry mask: bit q (1..14) set when direction q links into the particle; bit 0
// set on the first entry of its slot (a slot's entries follow it, up to the next
// flagged entry or the end of the row's range).
inline constexpr unsigned kFirstInSlot = 1u;
inline constexpr int kSlotWidth = 15;  // force (3), torque (3), stresslet r_u F_v (9)
// Slot storage: force and torque in one array (kForceWidth per slot), the
// stresslet in another (kStressWidth per slot, written only when it is summed),
// so that the sweep's stores and the reduction's loads touch only what they use.
inline constexpr int kForceWidth = 6, kStressWidth = 9;
static_assert(kForceWidth + kStressWidth == kSlotWidth);

struct BoundaryView {
  const int* x;                 // fluid cell x (its row is the entry's group)
  const unsigned short* mask;
  const int* particle;
  const int* slot;
};

struct RigidView {        // lattice units
  const double *x, *y, *z, *vx, *vy, *vz, *wx, *wy, *wz;
};

LBDEM_DECLARE_TARGET_BEGIN
// Entries [e0, e1) of row (y, z), in order: bounce-back of each entry's links and
// their momentum exchange into slot k = slot[e]: force of the fluid on the
// particle and r x F at acc[kForceWidth k ..], with `stresslet` r (x) F at
// acc_s[kStressWidth k ..] (r = x_b - X at minimum image along the periodic
// axes). One compiled copy (no inlining, no cloning) serves the fused rows and
// the post pass, so an entry gives the same bits in either (the compiler
// would otherwise contract multiply-adds differently in each context). Host
// builds fetch the store targets of the next row's entries [e1, next_end) for
// writing meanwhile (row y + 1, or row 0 of plane z + 1: entries [next_begin,
// next_end), next_begin < 0 meaning e1; none if empty), with fetch_loads also
// their outgoing populations for reading.
template <class T>
LBDEM_ONE_COPY void apply_row_entries(T* f, const Shape& s, double Ly, Layout layout,
                                      const BoundaryView& B, const RigidView& p, bool galilean,
                                      bool stresslet, int y, int z, long e0, long e1, double* acc,
                                      double* acc_s, long next_end = 0, bool fetch_loads = false,
                                      long next_begin = -1);
LBDEM_DECLARE_TARGET_END

// Entries of the fused pass, grouped by (y, z) row of their fluid cell: row r owns
// entries [row_start[r], row_start[r+1]). The bulk kernels leave covered cells
// unchanged (they store back what they loaded) and apply each row's entries right
// after the row, while its data is in cache. Entries whose fluid cell lies on a
// periodic boundary plane (or whose links reach rows of another thread) are not
// in the rows: they need the ghost fill / fold first and go through
// particle_bounce_back afterwards.
struct FusedLinks {
  const CoverFlag* covered;  // per row of Shape::nxv cells: nonzero where a particle covers the cell
  const long* row_start;   // ny*nz + 1
  BoundaryView cells;
  RigidView rigid;
  bool periodic_y, galilean;
  bool stresslet;          // also sum the stresslet (into acc_s); else only force and torque
  double* acc;             // kForceWidth per slot
  double* acc_s;           // kStressWidth per slot
  // Host fused steps by whole lines: skip lines whose cells are all covered and
  // blend only lines with covered cells (false: every line collided and blended,
  // the general path the fast-path benchmark compares against).
  bool skip_solid = true;
  // Host fused odd step by aligned lines (shift in registers, as the plain odd
  // step), or by the plain shifted loops (false).
  bool lines = true;
  // Host: while a row's entries run, fetch the next row's store targets for
  // writing (apply_row_entries' next_end), or not (false). Same results either way.
  bool fetch_next = true;
  // Row r's entries end at row_end[r] (rows with room to spare between them:
  // ParticleCoupling keeps each row's place between maps); nullptr: at row_start[r+1].
  const long* row_end = nullptr;
  // Host fused steps with several threads (OpenMP static partition of the ny*nz
  // rows into contiguous chunks of at least 2 * edge_rows rows, edge_rows = ny + 1:
  // the reach of a row's links): the rows next to another thread's rows run in
  // the rows too. Thread t stores epoch into handoff[t] once its first edge_rows
  // rows are swept with their entries, and waits for handoff[t + 1] >= epoch
  // before it sweeps its last edge_rows rows; so the entries that write into a
  // neighbour's rows come before (thread t + 1's first rows, into t's last rows)
  // or after (t's last rows, into t + 1's first rows) that neighbour's sweep of
  // them, never beside it, as within one thread. nullptr: those rows go to the
  // pass after the step. Every thread releases before it waits (2 * edge_rows
  // rows at least), so no wait can close a cycle; in practice thread t + 1 is long
  // past its first rows when t reaches its last ones.
  // handoff_rows[2 t], [2 t + 1]: the row after which thread t releases and the row
  // before which it waits (-1: none; host rows, set by ParticleCoupling).
  long* handoff = nullptr;
  const long* handoff_rows = nullptr;
  long epoch = 0;
  // Host fused steps: each row's entries run this many times in a row (default 1).
  // The entries read only populations they do not write (outgoing ones on the
  // fluid side, the bounced ones go to the solid side) and store their slot sums
  // (no accumulation), so a second run gives the same bits; it finds its lines
  // in cache, which is what the benchmark `fastpath/entries_in_cache` times.
  int entry_passes = 1;
};

// Applies the entries of all rows: row r = y + ny z owns entries
// [row_start[r], row_end[r]) (row_end nullptr: row_start[r+1]); rows run in
// parallel, the entries of a row in order (all entries of a slot lie in one row). fetch_next (host): the next row's
// link lines are fetched while a row's entries run (the same results either way).
template <class T>
void particle_bounce_back(T* f, const Shape& s, bool periodic_y, Layout layout, BoundaryView cells,
                          RigidView p, double* acc, double* acc_s, const long* row_start, bool galilean = true,
                          bool stresslet = true, bool fetch_next = false, const long* row_end = nullptr);

// Per-particle sums of the slots: particle i's slots are k = order[j] for j in
// [start[i], start[i+1]) (slots are stored in row order, where the sweep writes
// them), added in that order: force and torque (acc[kForceWidth k ..]) and, with
// width = kSlotWidth, the stresslet (acc_s[kStressWidth k ..]), into
// out[kSlotWidth i ..] (entries past width are 0). The same bits at any thread
// count and on a device.
struct SlotLists {
  const long* start;     // n + 1
  const int* order;      // start[n]: slot indices
  const double* acc;     // kForceWidth per slot
  const double* acc_s;   // kStressWidth per slot (read only for width kSlotWidth)
};
void reduce_slots(const SlotLists& lists, int n, int width, double* out);

}  // namespace lbdem
