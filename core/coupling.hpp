// Two-way coupling of rigid spheroids with the fluid (Ladd's moving bounce-back
// with Galilean-invariant momentum exchange). One coupled step:
//   1. on even steps (natural AA layout), by the remap schedule: map particles to
//      cells (row intervals); covered cells give their momentum to the particle,
//      uncovered cells are refilled with the equilibrium at the particle surface
//      velocity and the mean density of their fluid neighbours (the particle pays
//      that momentum); rebuild the boundary entries (one per fluid cell and linked
//      particle, with a direction mask) and their slots;
//   2. fluid step with the entries applied inside the AA kernels, row by row
//      (covered cells left unchanged); entries on periodic boundary planes or
//      across a thread's row range go after the ghost fill / fold. Each entry sums
//      its links' force, torque and stresslet into its slot (particle, row, x on
//      the edge or not), in x order;
//   3. per-particle sums over the slots in canonical order (fixed, thread-
//      independent), averaged over the last two steps;
//   4. rigid-body update of free particles.
#pragma once

#include <array>
#include <compare>
#include <vector>

#include "core/dem.hpp"
#include "core/device_array.hpp"
#include "core/fluid.hpp"
#include "core/particle_mapper.hpp"
#include "core/particles.hpp"
#include "kernels/particle_bb.hpp"
#include "kernels/particle_change.hpp"
#include "kernels/particle_map.hpp"

namespace lbdem {

template <class T>
class ParticleCoupling {
 public:
  // galilean: Galilean-invariant momentum exchange (Wen et al. 2014, the default)
  // or the classic form, which conserves fluid + particle momentum exactly.
  ParticleCoupling(Fluid<T>& fluid, Particles& particles, int bin = 4, bool galilean = true);
  void step();
  // Solid phase of step 4: with a DEM, contacts and integration (with its
  // sub-steps) replace the plain rigid-body update.
  void set_dem(Dem* dem) { dem_ = dem; }
  // Refill of uncovered cells: equilibrium at the surface velocity with the mean
  // fluid-neighbour density (the default), or that equilibrium plus the mean
  // non-equilibrium part of the same neighbours (extrapolated; keeps the local
  // shear of the cell's surroundings instead of resetting it to zero).
  enum class Refill { Equilibrium, Extrapolated };
  void set_refill(Refill r) { refill_ = r; }
  // Remapping schedule. The owner map, cover/uncover and link lists are rebuilt
  // on an even step once `every` steps have passed since the last map (2: every
  // even step, the exact default), or earlier once the particles' surfaces may
  // have moved `distance` cells since it (bound sum over steps of max_i |v_i| +
  // |w_i| max(r1, r2); 0: no such bound). In between, links keep their cells and
  // take the current particle velocities.
  void set_remap(int every, double distance) { remap_every_ = every; remap_distance_ = distance; }
  long remaps() const { return remaps_; }
  // After a map, patch the boundary entries only of rows within one row of a
  // cell whose owner changed, and in them only the entries of cells within one
  // cell of it (the default), or build every row afresh (the general path; the
  // same bits either way).
  void set_incremental_links(bool on) { incremental_links_ = on; }
  long rows_rebuilt() const { return rows_rebuilt_; }  // at the last map
  long rows_patched_in_place() const { return rows_in_place_; }  // of those, masks rewritten in place
  long cells_changed() const { return long(changed_.size()); }  // at the last map
  // Test hooks: every boundary entry as (row, x, particle, directions), sorted;
  // and whether each row's entries form its slots (each slot's entries in one run,
  // x ascending, the first flagged, one slot per particle, no empty slot, the slot
  // particles as listed, unused room marked, each particle's slot list exactly its
  // slots, ascending).
  struct EntryRecord {
    long row;
    int x, pid;
    unsigned mask;
    auto operator<=>(const EntryRecord&) const = default;
  };
  std::vector<EntryRecord> entry_records() const;
  bool slots_consistent() const;
  // Particle stresslets are a diagnostic: with every = k > 1 they are summed only
  // on the steps that end at a time t with t % k == 0 and the step before (the
  // two-step average of a sample at t); between those, Particles::stresslet is not
  // meaningful. Force and torque have the same bits either way. Default 1 (every step).
  void set_stresslet_interval(long every) { stresslet_every_ = every; }
  // Fast path: the host fused steps skip whole lines of covered cells and blend
  // only where a line has covered cells (default on; off for the benchmark's
  // general path). Same results either way (covered cells keep their values).
  void set_skip_solid(bool on) { skip_solid_ = on; }
  // Host fused odd step by aligned lines (default) or by the plain shifted loops
  // (FusedLinks::lines); the two agree to rounding.
  void set_fused_lines(bool on) { fused_lines_ = on; }
  // Host fused steps: fetch the next row's bounce-back store targets while a row's
  // entries run, or not (the default: measured 0.94-0.97 of the time without it on
  // this VM's quiet memory, perf-reports/2026-12-16-link-build.md; FusedLinks::
  // fetch_next). The boundary-plane pass after the sweep, on lines long gone from
  // the caches, fetches its next row's lines (set_fetch_post, default on). The
  // same bits either way.
  void set_fetch_next(bool on) { fetch_next_ = on; }
  // Host fused steps: run each row's entries `passes` times (FusedLinks::entry_passes;
  // the same bits for any passes >= 1): a diagnostic of their in-cache cost. 0 skips
  // them (no bounce-back on the fused rows: wrong dynamics, for timing only).
  void set_entry_passes(int passes) { entry_passes_ = passes < 0 ? 0 : passes; }
  void set_fetch_post(bool on) { fetch_post_ = on; }
  // Host fused steps with several threads: the rows next to another thread's rows
  // run in the sweep too, ordered by a hand-off between neighbouring threads
  // (FusedLinks::handoff; default on), or in the pass after the step (off). Used
  // when every thread's chunk has at least 2 (ny + 1) rows. The same bits either
  // way; takes effect at the next step.
  void set_thread_handoff(bool on) { handoff_on_ = on; links_threads_ = 0; }
  long post_entries() const;   // entries of the pass after the step
  // Benchmark hook (lbdem-bench-coupling, boundary_entries): the fused pass's
  // boundary entries of every row applied once more as a pass of their own, to the
  // populations as the last step left them (its layout) and the particles' state
  // (host: as they are now, after the step's update; offload builds: as the step
  // uploaded it), without the stresslet. Repeated calls give the same values (a
  // link's bounced population depends only on its outgoing one, which the pass
  // never writes, and on the particle), so a timing loop over it is steady. Not
  // for simulations.
  void rerun_fused_entries();
  long fused_links() const;    // links and entries that pass applies
  long fused_entries() const;
  // Restart state between steps (at an even step): owner map, the previous
  // step's force/torque/stresslet (two-step averaging) and the flags.
  struct State {
    std::vector<int> owner;
    std::vector<double> prev_f, prev_t, prev_s;
    int have_prev = 0, mapped = 0;
    int since_map = 0;      // steps since the last map
    double moved = 0;       // surface displacement bound since the last map, cells
  };
  State state() const;
  void restore(const State& s);
  const std::vector<int>& owner() const { return owner_; }   // interior index -> particle or -1
  const std::vector<CoverFlag>& covered() const { return covered_; }  // owner >= 0, rows of Shape::nxv
  long links() const { return n_links_; }
  long boundary_entries() const { return n_entries_; }
  long slots() const { return n_slots_; }
  long relayouts() const { return relayouts_; }  // link builds that laid every row out afresh
  // Wall time per phase since construction (seconds), for profiles and benchmarks.
  struct Timings {
    double map = 0, changes = 0, links = 0, fluid = 0, post = 0, reduce = 0, solid = 0;
    double fluid_even = 0;  // the part of `fluid` spent in even (AA natural layout) steps
    long steps = 0;
  };
  const Timings& timings() const { return tm_; }
  // Per-particle force of the last step alone (before two-step averaging).
  const std::vector<double>& last_force() const { return step_f_; }

 private:
  void remap();
  void build_covered();  // covered_ from owner_
  // cover / uncover against owner_prev_ (listed: changed_rows_ holds the changed
  // cells already), then links
  void handle_changes(bool first, bool listed = false);
  void build_links(bool incremental);  // incremental: only rows near changed_ cells
  void reduce(bool first_step, bool with_stresslet);
  RigidView rigid_view();  // particle state for the kernels (uploaded in offload builds)
  // The stresslet part of the slot buffer acc (after every slot's force and torque).
  double* stress_slots(double* acc) const { return acc + std::size_t(kForceWidth) * slot_pid_.size(); }
  void upload_links();     // entries, row offsets and slot lists to the kernel side

  Fluid<T>& fl_;
  Particles& p_;
  ParticleMapper mapper_;
  std::vector<int> owner_, owner_prev_;
  std::vector<CoverFlag> covered_;        // owner_ >= 0, rows padded to Shape::nxv
  bool covered_valid_ = false;            // covered_ matches owner_prev_ (updated per changed cell)
  // Boundary entries (one per fluid cell and linked particle): fused ones grouped
  // by row (fused_start_ .. row_end_), then the boundary-plane ones (post_start_ ..
  // post_end_, also by row).
  std::vector<int> ent_x_, ent_pid_, ent_slot_;
  std::vector<unsigned short> ent_mask_;
  std::vector<long> row_slot_start_;      // per row: its first slot (room to grow; unused: slot_pid_ -1)
  std::vector<int> slot_pid_;             // particle of each slot
  std::vector<long> slot_start_;          // per particle: its range of slot_order_
  std::vector<int> slot_order_;           // per particle, its slots (row-order indices) in canonical order
  std::vector<long> slot_block_count_;    // build_links scratch: per slot block and particle
  std::vector<double> slot_acc_;          // kForceWidth per slot, then kStressWidth per slot
  long n_links_ = 0;
  std::vector<double> step_f_, step_t_, prev_f_, prev_t_;   // 3 per particle
  std::vector<std::array<double, 9>> step_s_, prev_s_;
  std::vector<double> impulse_f_, impulse_t_;               // from cover/uncover
  struct ScratchEntry { int x, pid, slot; unsigned short mask; };  // slot: row-local
  std::vector<std::vector<ScratchEntry>> spill_;   // per row: entries that did not fit its place
  std::vector<unsigned char> spilled_;
  std::vector<int> row_slots_;                     // per row: slots
  std::vector<long> row_links_, dirty_rows_;
  std::vector<long> row_nf_, row_np_;              // per row: fused, boundary-plane entries
  // the previous layout while a fresh one is made (build_links)
  std::vector<long> old_fused_start_, old_post_start_, old_slot_start_, old_row_end_, old_post_end_;
  std::vector<int> old_ent_x_, old_ent_pid_, old_ent_slot_;
  std::vector<unsigned short> old_ent_mask_;
  std::vector<long> aff_start_, aff_next_;  // per row: its affected cells in aff_x_ (build_links)
  std::vector<int> aff_x_;
  std::vector<long> changed_;          // interior indices whose owner changed at the last map
  std::vector<std::vector<long>> changed_rows_;  // the same per row (found row-parallel)
  int links_threads_ = 0;              // thread count the post/fused split was made for
  bool handoff_on_ = true, handoff_ = false;  // asked for / used by the current links
  std::vector<long> handoff_flags_;          // per thread (FusedLinks::handoff)
  std::vector<long> handoff_rows_;           // per thread: release row, wait row
  long handoff_epoch_ = 0;
  std::vector<int> own_ghost_;                             // owner_ with ghost layers (build_links)
  // Per row: where its fused and boundary-plane entries and its slots start (with
  // room to grow, rows + 1), and where its entries end.
  std::vector<long> fused_start_, post_start_, row_end_, post_end_;
  long n_entries_ = 0, n_slots_ = 0, relayouts_ = 0;
  Layout last_layout_ = Layout::AAEven;  // of the last step's fluid pass
  bool have_prev_ = false;
  bool mapped_ = false;
  Dem* dem_ = nullptr;
  bool galilean_ = true;
  Refill refill_ = Refill::Equilibrium;
  bool incremental_links_ = true;
  long rows_rebuilt_ = 0, rows_in_place_ = 0;
  int remap_every_ = 2;
  long stresslet_every_ = 1;
  bool skip_solid_ = true;
  bool fused_lines_ = true;
  bool fetch_next_ = false;
  int entry_passes_ = 1;
  bool fetch_post_ = true;
  double remap_distance_ = 0;
  int since_map_ = 0;
  double moved_ = 0;
  bool need_links_ = false;  // after restore: links from the restored owner map
  long remaps_ = 0;
  Timings tm_;
  // Kernel-side copies (offload builds: device buffers, so the populations never
  // leave the device; host builds: the host vectors themselves). Uploaded when they
  // change: covered flags, entries and slot lists at a map, particle state per step.
  DeviceArray<CoverFlag> k_covered_;
  DeviceArray<int> k_ent_x_, k_ent_pid_, k_ent_slot_;
  DeviceArray<unsigned short> k_ent_mask_;
  DeviceArray<long> k_fused_start_, k_post_start_, k_row_end_, k_post_end_, k_slot_start_;
  DeviceArray<int> k_slot_order_;
  DeviceArray<double> k_slot_acc_, k_rigid_, k_sums_, k_change_out_;
  DeviceArray<ChangedCell> k_changed_;
  std::vector<double> rigid_, sums_, change_out_;  // packed state (offload), sums, change momenta
  std::vector<ChangedCell> changed_cells_;
  BoundaryView k_bv_{};
  RigidView k_rv_{};
};

extern template class ParticleCoupling<double>;
extern template class ParticleCoupling<float>;

}  // namespace lbdem
