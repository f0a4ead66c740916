#include "core/coupling.hpp"

#include <cmath>
#include <algorithm>
#include <array>
#include <chrono>
#if defined(__AVX512BW__)
#include <immintrin.h>
#endif
#include <stdexcept>

namespace lbdem {

using namespace d3q15;

namespace {
using clk = std::chrono::steady_clock;
double since(clk::time_point& t) {  // seconds since t; t becomes now
  const clk::time_point now = clk::now();
  const double d = std::chrono::duration<double>(now - t).count();
  t = now;
  return d;
}
}  // namespace

template <class T>
ParticleCoupling<T>::ParticleCoupling(Fluid<T>& fluid, Particles& particles, int bin, bool galilean)
    : fl_(fluid), p_(particles),
      mapper_(fluid.shape().nx, fluid.shape().ny, fluid.shape().nz, !fluid.params().walls, bin),
      galilean_(galilean) {
  if (fl_.params().scheme != Scheme::AA)
    throw std::invalid_argument("particles need the AA streaming scheme (lattice.scheme = \"aa\")");
  const Shape& s = fl_.shape();
  owner_.assign(std::size_t(s.interior()), -1);
  owner_prev_ = owner_;
}

template <class T>
void ParticleCoupling<T>::remap() {
  clk::time_point t = clk::now();
  // owner_prev_ holds the map before this one (equal to owner_ until here).
#if !defined(LBDEM_OFFLOAD)
  // Host: owner_ updated in place row by row, the changed cells listed on the way.
  const Shape& s0 = fl_.shape();
  changed_rows_.resize(std::size_t(s0.ny) * s0.nz);
  mapper_.map_update(p_, owner_.data(), changed_rows_.data());
  const bool listed = true;
#else
  mapper_.map(p_, owner_.data());
  const bool listed = false;
#endif
  tm_.map += since(t);
  // The first map only marks the cells a particle starts in: their fluid is not
  // handed over (the particle's own velocity was set by the caller).
  const bool first = !mapped_;
  mapped_ = true;
  ++remaps_;
  handle_changes(first, listed);
  for (const long m : changed_) owner_prev_[std::size_t(m)] = owner_[std::size_t(m)];  // the two maps agree again
  // Covered flags: only the changed cells move (all of them after a restore).
  if (covered_valid_) {
    const Shape& sh = fl_.shape();
    for (const long m : changed_)
      covered_[std::size_t(sh.nxv) * (m / sh.nx) + m % sh.nx] = owner_[m] >= 0;
    k_covered_.upload(covered_);
  } else {
    build_covered();
  }
  tm_.changes += since(t);
  build_links(true);
  tm_.links += since(t);
}

template <class T>
void ParticleCoupling<T>::build_covered() {
  const Shape& s = fl_.shape();
  // Covered flags in the bulk kernels' row length (nxv; ghost/padding cells: 0).
  covered_.assign(std::size_t(s.nxv) * s.ny * s.nz, 0);
  LBDEM_HOST_FOR
  for (long r = 0; r < long(s.ny) * s.nz; ++r)
    for (int x = 0; x < s.nx; ++x) covered_[std::size_t(s.nxv) * r + x] = owner_[long(s.nx) * r + x] >= 0;
  k_covered_.upload(covered_);
  covered_valid_ = true;
}

template <class T>
RigidView ParticleCoupling<T>::rigid_view() {
#if defined(LBDEM_OFFLOAD)
  const std::size_t n = p_.size();
  rigid_.resize(9 * n);
  const std::vector<double>* a[9] = {&p_.x, &p_.y, &p_.z, &p_.vx, &p_.vy, &p_.vz, &p_.wx, &p_.wy, &p_.wz};
  for (int k = 0; k < 9; ++k) std::copy_n(a[k]->data(), n, rigid_.data() + k * n);
  const double* d = k_rigid_.upload(rigid_);  // one copy per step
  return {d, d + n, d + 2 * n, d + 3 * n, d + 4 * n, d + 5 * n, d + 6 * n, d + 7 * n, d + 8 * n};
#else
  return {p_.x.data(), p_.y.data(), p_.z.data(), p_.vx.data(), p_.vy.data(), p_.vz.data(),
          p_.wx.data(), p_.wy.data(), p_.wz.data()};
#endif
}

template <class T>
void ParticleCoupling<T>::handle_changes(bool first, bool listed) {
  const Shape& s = fl_.shape();
  // Cover / uncover, in cell order (deterministic). Natural layout: slot q of the cell.
  const std::size_t n = p_.size();
  impulse_f_.assign(3 * n, 0.0);
  impulse_t_.assign(3 * n, 0.0);
  const bool per_y = !fl_.params().walls;
  // Changed cells, found row-parallel, then listed in cell order with the
  // neighbours that are fluid in both maps (the refill's baseline).
  const long rows = long(s.ny) * s.nz;
  std::vector<std::vector<long>>& changed = changed_rows_;  // capacity kept between maps
  changed.resize(rows);
  if (!listed) {  // (else the map listed them)
    LBDEM_HOST_FOR
    for (long r = 0; r < rows; ++r) {
      changed[r].clear();
      const int* a = owner_.data() + long(s.nx) * r;
      const int* b = owner_prev_.data() + long(s.nx) * r;
      for (int x = 0; x < s.nx; ++x)
        if (a[x] != b[x]) changed[r].push_back(x + long(s.nx) * r);
    }
  }
  changed_.clear();
  for (long r = 0; r < rows; ++r) changed_.insert(changed_.end(), changed[r].begin(), changed[r].end());
  const long nc = long(changed_.size());
  changed_cells_.resize(nc);
  LBDEM_HOST_FOR
  for (long k = 0; k < nc; ++k) {
    const long m = changed_[k];
    const int x = int(m % s.nx), y = int((m / s.nx) % s.ny), z = int(m / (long(s.nx) * s.ny));
    unsigned nb = 0;
    if (owner_[m] < 0)
      for (int q = 1; q < Q; ++q) {
        const int X = ((x + cx[q]) % s.nx + s.nx) % s.nx, Z = ((z + cz[q]) % s.nz + s.nz) % s.nz;
        int Y = y + cy[q];
        if (per_y) Y = (Y + s.ny) % s.ny;
        if (Y < 0 || Y >= s.ny) continue;
        const long mn = X + long(s.nx) * (Y + long(s.ny) * Z);
        if (owner_[mn] < 0 && owner_prev_[mn] < 0) nb |= 1u << q;
      }
    changed_cells_[k] = {x, y, z, owner_[m], owner_prev_[m], static_cast<unsigned short>(nb)};
  }
  // Where the populations live (the device in offload builds): refills and the
  // momentum of each changed cell, then added per particle in cell order.
  change_out_.resize(6 * std::size_t(nc));
  cover_uncover(fl_.populations(), s, per_y, first, refill_ == Refill::Extrapolated,
                k_changed_.upload(changed_cells_), nc, k_rv_, k_change_out_.kernel_ptr(change_out_));
  k_change_out_.download(change_out_);
  for (long k = 0; k < nc; ++k) {
    const ChangedCell& m = changed_cells_[k];
    const int i = change_particle(m, first);
    if (i < 0) continue;
    for (int d = 0; d < 3; ++d) {
      impulse_f_[3 * i + d] += change_out_[6 * k + d];
      impulse_t_[3 * i + d] += change_out_[6 * k + 3 + d];
    }
  }
}

// Links: per row, the directions of every fluid cell whose neighbour is covered
// (a bit mask) and the particles those neighbours belong to give one boundary
// entry per (cell, particle) with its row-local slot (particle, pass class); the
// rows are then copied to their places. After a map, only rows within one row of
// a changed cell are recomputed (the others keep their entries). Slots are
// numbered in a canonical order that does not depend on the thread count and are
// listed per particle, so every sum over them is deterministic.
template <class T>
void ParticleCoupling<T>::build_links(bool incremental) {
  const Shape& s = fl_.shape();
  const std::size_t n = p_.size();
  const bool per_y = !fl_.params().walls;
  const int nx = s.nx, ny = s.ny, nz = s.nz;
  const long rows = long(ny) * nz;
  // A row's entries run inside the kernel only if the row and all rows it can link
  // into are swept by the same thread (OpenMP static partition of the ny*nz rows):
  // covered cells store back what they loaded, which must not interleave with a
  // link write from another thread. Rows on periodic boundary planes need the
  // ghost fill / fold first. The cells x = 0 and x = nx - 1 run with their row
  // (their links through the x-periodic ghosts are fused too: apply_row_entries
  // also stores a bounced value that lands in an x ghost into its periodic image,
  // which the row's ghost fill copies). A row's entries all run in one pass, so
  // its slots are the same whichever pass (and however many threads) applies them.
  const int nthreads = exec::kRowFusion ? exec::max_threads() : 1;
  if (!incremental_links_ || nthreads != links_threads_ || long(row_nf_.size()) != rows ||
      long(row_end_.size()) != rows)
    incremental = false;
  links_threads_ = nthreads;
  // Rows next to another thread's rows run in the sweep too where the threads hand
  // off (FusedLinks::handoff): every chunk at least 2 (ny + 1) rows.
  const long edge_rows = long(ny) + 1;
  handoff_ = handoff_on_ && nthreads > 1 && rows / nthreads >= 2 * edge_rows;
  // libgomp static schedule: nthreads contiguous blocks, the first rows % nthreads one longer
  const long cq = rows / nthreads, crem = rows % nthreads, cbig = (cq + 1) * crem;
  auto chunk = [&](long row) { return row < cbig ? row / (cq + 1) : crem + (row - cbig) / std::max(1L, cq); };
  auto chunk_start = [&](long t) { return t < crem ? t * (cq + 1) : cbig + (t - crem) * cq; };
  if (handoff_) {  // thread t releases after row r0 + edge_rows - 1, waits before r1 - edge_rows
    handoff_rows_.assign(2 * std::size_t(nthreads), -1);
    for (long t = 0; t < nthreads; ++t) {
      if (t > 0) handoff_rows_[2 * t] = chunk_start(t) + edge_rows - 1;
      if (t + 1 < nthreads) handoff_rows_[2 * t + 1] = chunk_start(t + 1) - edge_rows;
    }
  }
  auto post_row = [&](long r, int y, int z) {
    if (z == 0 || z == nz - 1 || (per_y && (y == 0 || y == ny - 1))) return true;
    if (handoff_) return false;
    const long c = chunk(r);
    for (int dz = -1; dz <= 1; ++dz)
      for (int dy = -1; dy <= 1; ++dy) {
        const int Y = y + dy;
        if (Y < 0 || Y >= ny) continue;
        if (chunk(Y + long(ny) * (z + dz)) != c) return true;
      }
    return false;
  };
  const int* own = owner_.data();
  // The owner map with one ghost layer (periodic copies in x, z and, without walls,
  // y; -1 beyond walls), so that the mask pass below is shifted loads and the
  // owner lookups need no wrap-around.
  const long gx = nx + 2, gxy = gx * (ny + 2);
  auto G = [&](int x, int y, int z) { return (x + 1) + gx * (y + 1) + gxy * (z + 1); };
  long goff[Q];
  for (int q = 0; q < Q; ++q) goff[q] = cx[q] + gx * cy[q] + gxy * cz[q];
  // The particles behind the links of the cell at ghosted index g with mask m, in
  // order of their first direction, and each one's directions.
  auto owners = [&](const int* og, long g, unsigned m, int* pid, unsigned short* sub) {
    int k = 0;
    for (unsigned bits = m; bits; bits &= bits - 1) {
      const int q = __builtin_ctz(bits);
      const int o = og[g + goff[q]];
      int j = 0;
      while (j < k && pid[j] != o) ++j;
      if (j == k) { pid[k] = o; sub[k] = 0; ++k; }
      sub[j] = static_cast<unsigned short>(sub[j] | (1u << q));
    }
    return k;
  };
  // Rows to recompute: all, or those within one row (y, z) of a changed cell.
  std::vector<long>& dirty = dirty_rows_;
  dirty.clear();
  if (!incremental) {
    own_ghost_.assign(std::size_t(gxy) * (nz + 2), -1);
    LBDEM_HOST_FOR
    for (long r = 0; r < rows; ++r) {
      const int y = int(r % ny), z = int(r / ny);
      std::copy_n(own + long(nx) * r, nx, &own_ghost_[G(0, y, z)]);
    }
    row_slots_.assign(rows, 0);
    row_links_.assign(rows, 0);
    dirty.resize(rows);
    for (long r = 0; r < rows; ++r) dirty[r] = r;
  } else {
    // Per dirty row, the cells whose links may have changed (CSR aff_start_ /
    // aff_x_): those within one cell (x, y, z) of a changed cell, as a cell's links
    // depend only on its own owner and its neighbours'.
    aff_start_.assign(rows + 1, 0);
    auto each_row = [&](long m, auto&& emit) {
      const int x = int(m % nx), y = int((m / nx) % ny), z = int(m / (long(nx) * ny));
      for (int dz = -1; dz <= 1; ++dz)
        for (int dy = -1; dy <= 1; ++dy) {
          int Y = y + dy, Z = z + dz;
          if (Y < 0 || Y >= ny) {
            if (!per_y) continue;
            Y = (Y + ny) % ny;
          }
          Z = (Z + nz) % nz;
          emit(Y + long(ny) * Z, x);
        }
    };
    for (const long m : changed_) {
      const int x = int(m % nx), y = int((m / nx) % ny), z = int(m / (long(nx) * ny));
      own_ghost_[G(x, y, z)] = own[m];
      each_row(m, [&](long r, int) { aff_start_[r + 1] += 3; });
    }
    for (long r = 0; r < rows; ++r) {
      if (aff_start_[r + 1]) dirty.push_back(r);
      aff_start_[r + 1] += aff_start_[r];
    }
    aff_x_.resize(std::size_t(aff_start_[rows]));
    aff_next_.assign(aff_start_.begin(), aff_start_.end() - 1);
    for (const long m : changed_)
      each_row(m, [&](long r, int x) {
        int* a = &aff_x_[std::size_t(aff_next_[r])];
        a[0] = x == 0 ? nx - 1 : x - 1;
        a[1] = x;
        a[2] = x == nx - 1 ? 0 : x + 1;
        aff_next_[r] += 3;
      });
  }
  // Ghost copies: x per row, then the y and z ghost planes.
  LBDEM_HOST_FOR
  for (long r = 0; r < rows; ++r) {
    int* g = &own_ghost_[G(0, int(r % ny), int(r / ny))];
    g[-1] = g[nx - 1];
    g[nx] = g[0];
  }
  for (int z = 0; z < nz; ++z)
    if (per_y) {
      std::copy_n(&own_ghost_[G(-1, ny - 1, z)], gx, &own_ghost_[G(-1, -1, z)]);
      std::copy_n(&own_ghost_[G(-1, 0, z)], gx, &own_ghost_[G(-1, ny, z)]);
    }
  std::copy_n(&own_ghost_[G(-1, -1, nz - 1)], gxy, &own_ghost_[G(-1, -1, -1)]);
  std::copy_n(&own_ghost_[G(-1, -1, 0)], gxy, &own_ghost_[G(-1, -1, nz)]);
  const int* og = own_ghost_.data();
  // Per dirty row: after a map, a patch (the entries of cells within one cell of
  // a changed cell made afresh, the others kept: patch_row); in a fresh build,
  // masks (vectorised), then one entry per (fluid cell, particle) with its
  // row-local slot (particles in order of their first entry) and the first-in-slot
  // flag (the slot's first entry in x order), sorted by slot (build_row). Each
  // row keeps its place in the entry and slot arrays between maps, with room to
  // grow (start[r] .. start[r + 1], used up to row_end_ / post_end_ and
  // row_slots_): a rebuilt row that fits goes straight to its place; one that does
  // not (and every row of a fresh build) goes to spill_[r], and then all rows are
  // laid out afresh. Where a row lies does not change any sum (each slot's sum is
  // its own, the reduction adds in row order).
  const long ndirty = long(dirty.size());
  rows_rebuilt_ = ndirty;
  rows_in_place_ = 0;
  const bool have_layout = incremental;  // (a fresh build: no layout to keep)
  if (!incremental) {
    row_nf_.assign(rows, 0);
    row_np_.assign(rows, 0);
  }
  spill_.resize(rows);
  spilled_.assign(rows, 0);
  // entries [0, n) of row r (sorted by slot, row-local slots) into its place
  auto place_row = [&](long r, bool plane, const ScratchEntry* se, long n) {
    row_end_[r] = fused_start_[r] + (plane ? 0 : n);
    post_end_[r] = post_start_[r] + (plane ? n : 0);
    long e = plane ? post_start_[r] : fused_start_[r];
    const long s0 = row_slot_start_[r];
    for (long k = 0; k < n; ++k, ++e) {
      const long slot = s0 + se[k].slot;
      ent_x_[e] = se[k].x;
      ent_mask_[e] = se[k].mask;
      ent_pid_[e] = se[k].pid;
      ent_slot_[e] = int(slot);
      slot_pid_[slot] = se[k].pid;
    }
    for (long k = s0 + row_slots_[r]; k < row_slot_start_[r + 1]; ++k) slot_pid_[k] = -1;  // unused room
  };
  // A rebuilt row: its entries out[0, ne) with row-local slots (ns of them) and nl
  // links, sorted by slot (each slot's entries contiguous: the kernel sums a slot
  // in one run; stable counting sort, x order kept within a slot; `sorted`: they
  // are already), into the row's place when it fits, else into spill_[r].
  auto store_row = [&](long r, bool plane_row, const ScratchEntry* out, long ne, int ns, long nl, bool sorted) {
    thread_local std::vector<int> cnt;
    thread_local std::vector<ScratchEntry> by_slot;
    row_slots_[r] = ns;
    row_links_[r] = nl;
    row_nf_[r] = plane_row ? 0 : ne;
    row_np_[r] = plane_row ? ne : 0;
    if (!sorted) {
      cnt.assign(std::size_t(ns) + 1, 0);
      for (long k = 0; k < ne; ++k) ++cnt[std::size_t(out[k].slot) + 1];
      for (int k = 0; k < ns; ++k) cnt[k + 1] += cnt[k];
      by_slot.resize(std::size_t(ne));
      for (long k = 0; k < ne; ++k) by_slot[std::size_t(cnt[std::size_t(out[k].slot)]++)] = out[k];
      out = by_slot.data();
    }
    const bool fits = have_layout && ns <= row_slot_start_[r + 1] - row_slot_start_[r] &&
                      ne <= (plane_row ? post_start_[r + 1] - post_start_[r] : fused_start_[r + 1] - fused_start_[r]);
    if (fits) {
      place_row(r, plane_row, out, ne);
    } else {
      spill_[r].assign(out, out + ne);
      spilled_[r] = 1;
    }
  };
  // A row rebuilt from scratch: masks (vectorised), then one entry per (fluid cell,
  // particle) with its row-local slot (particles in order of their first entry)
  // and the first-in-slot flag (the slot's first entry in x order).
  auto build_row = [&](long r, int y, int z, long g0) {
    // per-thread scratch, kept between rows and maps: masks, the cells with links
    // as a bitmap, the row's entries in x order, its particles in slot order, each
    // particle's slot + 1 (0: none yet; reset after the row)
    thread_local std::vector<unsigned short> m_row;
    thread_local std::vector<unsigned long long> bm;
    thread_local std::vector<int> o_row, seen, slot_of;
    thread_local std::vector<ScratchEntry> ex;
    m_row.resize(nx);
    o_row.resize(nx);
    if (slot_of.size() < n) slot_of.assign(n, 0);
    const int* nb[Q];
    for (int q = 0; q < Q; ++q) nb[q] = og + g0 + goff[q];
    // vectorised (shifted loads): the link mask and, where all links of the cell go
    // into one particle (most cells), that particle (else -2: owners() sorts them out)
    unsigned short* __restrict mrow = m_row.data();
    int* __restrict orow = o_row.data();
#pragma GCC ivdep
    for (int x = 0; x < nx; ++x) {
      unsigned m = 0, lo = ~0u;  // lo: as unsigned, no owner (-1) is the largest value
      int hi = -1;
      for (int q = 1; q < Q; ++q) {
        const int o = nb[q][x];
        m |= unsigned(o >= 0) << q;
        hi = std::max(hi, o);
        lo = std::min(lo, unsigned(o));
      }
      mrow[x] = static_cast<unsigned short>(nb[0][x] >= 0 ? 0u : m);  // covered cells have no links
      orow[x] = unsigned(hi) == lo ? hi : -2;
    }
    // the cells with links, visited in x order through the bitmap (no branch per cell)
    const int nw = (nx + 63) / 64;
    bm.assign(std::size_t(nw), 0ull);
    {
      int x = 0;
#if defined(__AVX512BW__)
      for (; x + 32 <= nx; x += 32) {
        const __m512i v = _mm512_loadu_si512(mrow + x);
        bm[std::size_t(x >> 6)] |= static_cast<unsigned long long>(_mm512_test_epi16_mask(v, v)) << (x & 63);
      }
#endif
      for (; x < nx; ++x) bm[std::size_t(x >> 6)] |= static_cast<unsigned long long>(mrow[x] != 0) << (x & 63);
    }
    // room for every entry: at most one per particle behind a cell's links (Q - 1)
    long cells_l = 0;
    for (int w = 0; w < nw; ++w) cells_l += __builtin_popcountll(bm[std::size_t(w)]);
    const std::size_t cap = std::size_t(cells_l) * (Q - 1);
    if (ex.size() < cap) ex.resize(cap);
    if (seen.size() < cap) seen.resize(cap);
    ScratchEntry* __restrict out = ex.data();
    int* __restrict sn = seen.data();
    long ne = 0, nl = 0;
    int ns = 0;
    int pid[Q];
    unsigned short sub[Q];
    for (int w = 0; w < nw; ++w)
      for (unsigned long long bits = bm[std::size_t(w)]; bits; bits &= bits - 1) {
        const int x = 64 * w + __builtin_ctzll(bits);
        const unsigned m = mrow[x];
        nl += __builtin_popcount(m);
        int k = 1;
        if (orow[x] >= 0) {
          pid[0] = orow[x];
          sub[0] = static_cast<unsigned short>(m);
        } else {
          k = owners(og, g0 + x, m, pid, sub);
        }
        for (int j = 0; j < k; ++j) {
          // row-local slot: position of the particle among the row's particles
          int& so = slot_of[std::size_t(pid[j])];
          unsigned short em = sub[j];
          if (so == 0) {
            sn[ns++] = pid[j];
            so = ns;
            em = static_cast<unsigned short>(em | kFirstInSlot);
          }
          out[ne++] = {x, pid[j], so - 1, em};
        }
      }
    for (int k = 0; k < ns; ++k) slot_of[std::size_t(sn[k])] = 0;
    store_row(r, post_row(r, y, z), out, ne, ns, nl, false);
  };
  // A row patched after a map: the entries of its affected cells (aff_x_) made
  // afresh, the others kept from its place. Slots keep their order (particles no
  // longer in the row drop out, new ones follow), each slot's entries merged in x
  // order with the first flagged. The numbering of a row's slots differs from a
  // fresh build's, which changes no sum: a particle has one slot per row, its
  // slots are added in row order, each slot's entries in x order.
  auto patch_row = [&](long r, int y, int z, long g0) {
    thread_local std::vector<int> ax, spid, next, fstart, pslot;
    thread_local std::vector<unsigned char> amark;
    thread_local std::vector<ScratchEntry> fresh, fsorted, outp;
    if (amark.size() < std::size_t(nx)) amark.assign(std::size_t(nx), 0);
    if (pslot.size() < n) pslot.assign(n, 0);
    ax.assign(aff_x_.begin() + aff_start_[r], aff_x_.begin() + aff_start_[r + 1]);
    std::sort(ax.begin(), ax.end());
    ax.erase(std::unique(ax.begin(), ax.end()), ax.end());
    for (const int x : ax) amark[std::size_t(x)] = 1;
    const bool plane_row = post_row(r, y, z);  // as at the last build (same thread count)
    const long e0 = plane_row ? post_start_[r] : fused_start_[r], e1 = plane_row ? post_end_[r] : row_end_[r];
    // In place, where the affected cells link into the same particles as before and
    // only their directions changed (most patched rows: a covered or uncovered cell
    // changes its own row's entries, its neighbours in the rows around it mostly
    // just gain or lose a direction): the masks are rewritten where they lie, the
    // slots, their order and the first flags stay. Otherwise the merge below.
    thread_local std::vector<ScratchEntry> now;  // the affected cells' entries now, in x order
    now.clear();
    for (const int x : ax) {
      const long g = g0 + x;
      if (og[g] >= 0) continue;  // covered: no links
      unsigned m = 0;
      for (int q = 1; q < Q; ++q) m |= unsigned(og[g + goff[q]] >= 0) << q;
      if (!m) continue;
      int pid[Q];
      unsigned short sub[Q];
      const int k = owners(og, g, m, pid, sub);
      for (int j = 0; j < k; ++j) now.push_back({x, pid[j], 0, sub[j]});
    }
    {
      thread_local std::vector<long> was;  // the row's entries on affected cells
      was.clear();
      for (long e = e0; e < e1; ++e)
        if (amark[std::size_t(ent_x_[e])]) was.push_back(e);
      bool same = now.size() == was.size();
      for (std::size_t k = 0; same && k < now.size(); ++k) {  // each entry now: its entry before
        std::size_t j = 0;
        while (j < was.size() && (ent_x_[was[j]] != now[k].x || ent_pid_[was[j]] != now[k].pid)) ++j;
        if (j == was.size()) same = false;
        else now[k].slot = int(j);
      }
      if (same) {
        long dl = 0;
        for (const ScratchEntry& se : now) {
          unsigned short& mk = ent_mask_[was[std::size_t(se.slot)]];
          dl += __builtin_popcount(unsigned(se.mask)) - __builtin_popcount(unsigned(mk) & ~kFirstInSlot);
          mk = static_cast<unsigned short>(se.mask | (mk & kFirstInSlot));
        }
        row_links_[r] += dl;
        std::fill(amark.begin(), amark.begin() + nx, 0);
#pragma omp atomic
        ++rows_in_place_;
        return;
      }
    }
    const long s0 = row_slot_start_[r];
    const int ns_old = row_slots_[r];
    spid.clear();  // particle of each slot: the old ones, then the new ones
    for (int k = 0; k < ns_old; ++k) {
      const int q = slot_pid_[std::size_t(s0 + k)];
      spid.push_back(q);
      pslot[std::size_t(q)] = k + 1;
    }
    // fresh entries of the affected cells (now), in x order, with their row-local slots
    fresh.clear();
    for (const ScratchEntry& se : now) {
      int& so = pslot[std::size_t(se.pid)];
      if (so == 0) {
        spid.push_back(se.pid);
        so = int(spid.size());
      }
      fresh.push_back({se.x, se.pid, so - 1, se.mask});
    }
    const int ns_all = int(spid.size());
    // fresh entries by slot (stable: x order kept)
    fstart.assign(std::size_t(ns_all) + 1, 0);
    for (const ScratchEntry& se : fresh) ++fstart[std::size_t(se.slot) + 1];
    for (int k = 0; k < ns_all; ++k) fstart[k + 1] += fstart[k];
    fsorted.resize(fresh.size());
    next.assign(fstart.begin(), fstart.end() - 1);
    for (const ScratchEntry& se : fresh) fsorted[std::size_t(next[std::size_t(se.slot)]++)] = se;
    // per slot in order: its kept entries (the old ones off the affected cells:
    // the old entries run by slot, x ascending within a slot) merged by x with its
    // fresh ones; a slot left without entries drops out of the numbering
    outp.resize(std::size_t(e1 - e0) + fresh.size());
    ScratchEntry* __restrict o = outp.data();
    int ns = 0;  // slots with entries so far
    long ne = 0, nl = 0, e = e0;
    for (int k = 0; k < ns_all; ++k) {
      const int ks = ns;
      const long ne0 = ne;
      long jf = fstart[std::size_t(k)];
      const long jf1 = fstart[std::size_t(k) + 1];
      for (;;) {
        // next kept entry of slot k (skipping the affected cells)
        while (e < e1 && ent_slot_[e] - s0 == k && amark[std::size_t(ent_x_[e])]) ++e;
        const bool have_old = e < e1 && ent_slot_[e] - s0 == k;
        if (!have_old && jf >= jf1) break;
        ScratchEntry se;
        if (have_old && (jf >= jf1 || ent_x_[e] < fsorted[std::size_t(jf)].x)) {
          se = {ent_x_[e], ent_pid_[e], ks, static_cast<unsigned short>(ent_mask_[e] & ~kFirstInSlot)};
          ++e;
        } else {
          se = fsorted[std::size_t(jf++)];
          se.slot = ks;
        }
        nl += __builtin_popcount(unsigned(se.mask));
        if (ne == ne0) se.mask = static_cast<unsigned short>(se.mask | kFirstInSlot);
        o[ne++] = se;
      }
      if (ne > ne0) ++ns;
    }
    for (const int q : spid) pslot[std::size_t(q)] = 0;
    std::fill(amark.begin(), amark.begin() + nx, 0);
    store_row(r, plane_row, o, ne, ns, nl, true);
  };
  LBDEM_HOST_FOR
  for (long d = 0; d < ndirty; ++d) {
    const long r = dirty[d];
    const int y = int(r % ny), z = int(r / ny);
    const long g0 = G(0, y, z);
    if (have_layout) {
      constexpr long kAhead = 2;
      // directions 0 and one per other (y, z) row of the owner map: its nine rows
      static constexpr int kPlaneDir[9] = {0, 3, 4, 5, 6, 7, 8, 9, 10};
      // fetch what the row after next will read (its entries, slots and owner
      // lines), which lie far apart in memory: the patch is latency-bound
      if (d + kAhead < ndirty) {
        const long rn = dirty[d + kAhead];
        const bool pn = post_row(rn, int(rn % ny), int(rn / ny));
        const long f0 = pn ? post_start_[rn] : fused_start_[rn], f1 = pn ? post_end_[rn] : row_end_[rn];
        for (long e = f0; e < f1; e += 16) {
          __builtin_prefetch(&ent_x_[e]);
          __builtin_prefetch(&ent_pid_[e]);
          __builtin_prefetch(&ent_slot_[e]);
          __builtin_prefetch(&ent_mask_[e]);
        }
        __builtin_prefetch(&slot_pid_[row_slot_start_[rn]]);
        const long gn = G(0, int(rn % ny), int(rn / ny));
        for (long k = aff_start_[rn]; k < aff_start_[rn + 1]; k += 3)
          for (int q = 0; q < 9; ++q) __builtin_prefetch(og + gn + aff_x_[k + 1] + goff[kPlaneDir[q]]);
      }
      patch_row(r, y, z, g0);
    } else {
      build_row(r, y, z, g0);
    }
  }
  n_links_ = 0;
  long n_entries = 0;
  bool relayout = !have_layout;
  for (long r = 0; r < rows; ++r) {
    n_links_ += row_links_[r];
    n_entries += row_nf_[r] + row_np_[r];
    relayout = relayout || spilled_[r];
  }
  n_entries_ = n_entries;
  if (relayout) {
    // A fresh layout: every row copied to its new place, from spill_ or from the
    // old arrays (its slots renumbered to the new slot start).
    ++relayouts_;
    std::swap(fused_start_, old_fused_start_);
    std::swap(post_start_, old_post_start_);
    std::swap(row_slot_start_, old_slot_start_);
    std::swap(row_end_, old_row_end_);
    std::swap(post_end_, old_post_end_);
    std::swap(ent_x_, old_ent_x_);
    std::swap(ent_mask_, old_ent_mask_);
    std::swap(ent_pid_, old_ent_pid_);
    std::swap(ent_slot_, old_ent_slot_);
    auto room = [](long m) { return m + m / 4 + 4; };
    fused_start_.assign(rows + 1, 0);
    post_start_.assign(rows + 1, 0);
    row_slot_start_.assign(rows + 1, 0);
    row_end_.resize(rows);
    post_end_.resize(rows);
    for (long r = 0; r < rows; ++r) {
      fused_start_[r + 1] = fused_start_[r] + room(row_nf_[r]);
      row_slot_start_[r + 1] = row_slot_start_[r] + room(row_slots_[r]);
    }
    // fused entries (fluid cell off the periodic boundary planes) first, grouped by
    // row; then the boundary-plane entries, which run after the ghost fill / fold
    post_start_[0] = fused_start_[rows];
    for (long r = 0; r < rows; ++r) post_start_[r + 1] = post_start_[r] + room(row_np_[r]);
    const long total = post_start_[rows];
    ent_x_.resize(total); ent_mask_.resize(total);
    ent_pid_.resize(total); ent_slot_.resize(total);
    slot_pid_.assign(row_slot_start_[rows], -1);
    LBDEM_HOST_FOR
    for (long r = 0; r < rows; ++r) {
      if (spilled_[r]) {
        std::vector<ScratchEntry>& sp = spill_[r];
        place_row(r, row_np_[r] > 0, sp.data(), long(sp.size()));
        sp.clear();
        continue;
      }
      row_end_[r] = fused_start_[r] + row_nf_[r];
      post_end_[r] = post_start_[r] + row_np_[r];
      const long shift = row_slot_start_[r] - old_slot_start_[r];
      for (int pass = 0; pass < 2; ++pass) {
        long e = pass ? post_start_[r] : fused_start_[r];
        for (long o = pass ? old_post_start_[r] : old_fused_start_[r], o1 = pass ? old_post_end_[r] : old_row_end_[r];
             o < o1; ++o, ++e) {
          ent_x_[e] = old_ent_x_[o];
          ent_mask_[e] = old_ent_mask_[o];
          ent_pid_[e] = old_ent_pid_[o];
          ent_slot_[e] = int(old_ent_slot_[o] + shift);
          slot_pid_[ent_slot_[e]] = old_ent_pid_[o];
        }
      }
    }
  }
  const long nslots = long(slot_pid_.size());
  // Slots stored in row order (slot k at acc[kForceWidth k], its stresslet after
  // all slots' forces, stress_slots(), at kStressWidth k), so that the sweep's
  // slot stores run forward through memory (stored per particle instead, the
  // stores scatter over the whole buffer: measured 6-12 ms more per step at
  // alpha 0.4, phi 0.4). The reduction adds particle i's slots in canonical order
  // (ascending k) through slot_order_[slot_start_[i] .. slot_start_[i+1]).
  // A counting sort by particle over a fixed number of slot blocks (counts per block,
  // then each block fills its particles' places in ascending k): the same lists as
  // one serial pass, in parallel.
  constexpr long kBlocks = 16;
  const long bsize = (nslots + kBlocks - 1) / kBlocks;
  std::vector<long>& bcount = slot_block_count_;
  bcount.assign(std::size_t(kBlocks) * n, 0);
  LBDEM_HOST_FOR
  for (long b = 0; b < kBlocks; ++b) {
    long* c = bcount.data() + std::size_t(b) * n;
    for (long k = b * bsize, k1 = std::min(nslots, k + bsize); k < k1; ++k)
      if (slot_pid_[k] >= 0) ++c[slot_pid_[k]];
  }
  slot_start_.assign(n + 1, 0);
  for (std::size_t i = 0; i < n; ++i) {  // block b's first place for particle i
    long at = slot_start_[i];
    for (long b = 0; b < kBlocks; ++b) {
      const long c = bcount[std::size_t(b) * n + i];
      bcount[std::size_t(b) * n + i] = at;
      at += c;
    }
    slot_start_[i + 1] = at;
  }
  slot_order_.resize(slot_start_[n]);
  LBDEM_HOST_FOR
  for (long b = 0; b < kBlocks; ++b) {
    long* next = bcount.data() + std::size_t(b) * n;
    for (long k = b * bsize, k1 = std::min(nslots, k + bsize); k < k1; ++k)
      if (slot_pid_[k] >= 0) slot_order_[next[slot_pid_[k]]++] = int(k);
  }
  n_slots_ = slot_start_[n];
  // Every slot is stored before it is added to (kFirstInSlot), so the buffer only
  // grows, with headroom (no reallocation, copy and page faults at each map).
  const std::size_t need = std::size_t(kSlotWidth) * nslots;
  if (slot_acc_.size() < need) slot_acc_.resize(need + need / 4);
  upload_links();
}

template <class T>
void ParticleCoupling<T>::upload_links() {
  k_bv_ = {k_ent_x_.upload(ent_x_), k_ent_mask_.upload(ent_mask_), k_ent_pid_.upload(ent_pid_),
           k_ent_slot_.upload(ent_slot_)};
  k_fused_start_.upload(fused_start_);
  k_post_start_.upload(post_start_);
  k_row_end_.upload(row_end_);
  k_post_end_.upload(post_end_);
  k_slot_start_.upload(slot_start_);
  k_slot_order_.upload(slot_order_);
  k_slot_acc_.kernel_ptr(slot_acc_);  // written by the kernels before it is read
}

template <class T>
void ParticleCoupling<T>::reduce(bool with_impulse, bool with_stresslet) {
  const std::size_t n = p_.size();
  step_f_.resize(3 * n);
  step_t_.resize(3 * n);
  step_s_.resize(n);
  // Each particle adds its slots in canonical order (kernel, through its order list):
  // the same bits at any thread count and on a device; only the sums come back.
  constexpr int W = kSlotWidth;
  sums_.resize(std::size_t(W) * n);
  double* acc = k_slot_acc_.kernel_ptr(slot_acc_);
  const SlotLists lists{k_slot_start_.kernel_ptr(slot_start_), k_slot_order_.kernel_ptr(slot_order_), acc,
                        stress_slots(acc)};
  reduce_slots(lists, int(n), with_stresslet ? W : kForceWidth, k_sums_.kernel_ptr(sums_));
  k_sums_.download(sums_);
  for (std::size_t i = 0; i < n; ++i) {
    const double* acc = sums_.data() + std::size_t(W) * i;
    for (int d = 0; d < 3; ++d) {
      step_f_[3 * i + d] = acc[d] + (with_impulse ? impulse_f_[3 * i + d] : 0.0);
      step_t_[3 * i + d] = acc[3 + d] + (with_impulse ? impulse_t_[3 * i + d] : 0.0);
    }
    for (int k = 0; k < 9; ++k) step_s_[i][k] = acc[6 + k];
  }
  // Average over the last two steps (damps the oscillation that map changes cause).
  if (!have_prev_) { prev_f_ = step_f_; prev_t_ = step_t_; prev_s_ = step_s_; have_prev_ = true; }
  for (std::size_t i = 0; i < n; ++i) {
    p_.fx[i] = 0.5 * (step_f_[3 * i] + prev_f_[3 * i]);
    p_.fy[i] = 0.5 * (step_f_[3 * i + 1] + prev_f_[3 * i + 1]);
    p_.fz[i] = 0.5 * (step_f_[3 * i + 2] + prev_f_[3 * i + 2]);
    p_.tx[i] = 0.5 * (step_t_[3 * i] + prev_t_[3 * i]);
    p_.ty[i] = 0.5 * (step_t_[3 * i + 1] + prev_t_[3 * i + 1]);
    p_.tz[i] = 0.5 * (step_t_[3 * i + 2] + prev_t_[3 * i + 2]);
    for (int k = 0; k < 9; ++k) p_.stresslet[i][k] = 0.5 * (step_s_[i][k] + prev_s_[i][k]);
  }
  prev_f_ = step_f_; prev_t_ = step_t_; prev_s_ = step_s_;
}

template <class T>
void ParticleCoupling<T>::step() {
  const bool even = fl_.time() % 2 == 0;
  k_rv_ = rigid_view();
  bool remapped = false;
  if (even) {
    if (!mapped_ || since_map_ >= remap_every_ || (remap_distance_ > 0 && moved_ > remap_distance_)) {
      remap();
      remapped = true;
      since_map_ = 0;
      moved_ = 0;
      need_links_ = false;
    } else if (need_links_) {  // restored between maps: the links of the restored owner map
      build_covered();
      build_links(false);
      need_links_ = false;
    }
  }
  // The fused rows are split for the thread count the links were built with (one
  // chunk of rows per thread, FusedLinks::handoff): after a change of the count
  // between maps (or of set_thread_handoff) the links are built afresh first.
  if (mapped_ && !need_links_ && exec::kRowFusion && exec::max_threads() != links_threads_) build_links(false);
  const BoundaryView bv = k_bv_;
  const RigidView rv = k_rv_;
  double* acc = k_slot_acc_.kernel_ptr(slot_acc_);
  double* acc_s = stress_slots(acc);
  // Stresslet only where a sample will read it: the step that ends on a sampling
  // time and the one before it (two-step average).
  const long t_end = fl_.time() + 1;
  const bool with_s = stresslet_every_ <= 1 || t_end % stresslet_every_ == 0 ||
                      (t_end + 1) % stresslet_every_ == 0;
  FusedLinks fused{k_covered_.kernel_ptr(covered_), k_fused_start_.kernel_ptr(fused_start_), bv, rv,
                   !fl_.params().walls, galilean_, with_s, acc, acc_s, skip_solid_, fused_lines_, fetch_next_,
                   k_row_end_.kernel_ptr(row_end_)};
  if (handoff_) {
    handoff_flags_.resize(std::size_t(links_threads_), 0);
    fused.handoff = handoff_flags_.data();
    fused.handoff_rows = handoff_rows_.data();
    fused.epoch = ++handoff_epoch_;
  }
  fused.entry_passes = entry_passes_;
  clk::time_point t = clk::now();
  fl_.set_fused_links(&fused);
  const Layout lay = fl_.step();
  last_layout_ = lay;
  fl_.set_fused_links(nullptr);
  {
    const double dt = since(t);
    tm_.fluid += dt;
    if (even) tm_.fluid_even += dt;
  }
  // Links on the periodic boundary planes: after the ghost fill / fold.
  const Shape& sh = fl_.shape();
  particle_bounce_back(fl_.populations(), sh, !fl_.params().walls, lay, bv, rv, acc, acc_s,
                       k_post_start_.kernel_ptr(post_start_), galilean_, with_s, fetch_post_,
                       k_post_end_.kernel_ptr(post_end_));
  tm_.post += since(t);
  reduce(remapped, with_s);
  tm_.reduce += since(t);
  ++tm_.steps;
  // Bound on how far any particle surface moved this step (for the remap schedule).
  double m = 0;
  for (std::size_t i = 0; i < p_.size(); ++i) {
    const double v = std::sqrt(p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i] + p_.vz[i] * p_.vz[i]);
    const double w = std::sqrt(p_.wx[i] * p_.wx[i] + p_.wy[i] * p_.wy[i] + p_.wz[i] * p_.wz[i]);
    m = std::max(m, v + w * std::max(p_.r1[i], p_.r2[i]));
  }
  moved_ += m;
  ++since_map_;
  if (dem_) {
    dem_->advance(1.0);
  } else {
    const Shape& s = fl_.shape();
    integrate_rigid_bodies(p_, 1.0, {double(s.nx), double(s.ny), double(s.nz)},
                           {true, !fl_.params().walls, true});
  }
  tm_.solid += since(t);
}

template <class T>
void ParticleCoupling<T>::rerun_fused_entries() {
  if (tm_.steps == 0) return;
  double* acc = k_slot_acc_.kernel_ptr(slot_acc_);
  particle_bounce_back(fl_.populations(), fl_.shape(), !fl_.params().walls, last_layout_, k_bv_, k_rv_, acc,
                       stress_slots(acc), k_fused_start_.kernel_ptr(fused_start_), galilean_, false, false,
                       k_row_end_.kernel_ptr(row_end_));
}

template <class T>
std::vector<typename ParticleCoupling<T>::EntryRecord> ParticleCoupling<T>::entry_records() const {
  std::vector<EntryRecord> out;
  const long rows = long(row_end_.size());
  for (long r = 0; r < rows; ++r)
    for (int pass = 0; pass < 2; ++pass)
      for (long e = pass ? post_start_[r] : fused_start_[r], e1 = pass ? post_end_[r] : row_end_[r]; e < e1; ++e)
        out.push_back({r, ent_x_[e], ent_pid_[e], unsigned(ent_mask_[e] & ~kFirstInSlot)});
  std::sort(out.begin(), out.end());
  return out;
}

template <class T>
bool ParticleCoupling<T>::slots_consistent() const {
  const long rows = long(row_end_.size());
  for (long r = 0; r < rows; ++r) {
    const long s0 = row_slot_start_[r], ns = row_slots_[r];
    if (ns > row_slot_start_[r + 1] - s0) return false;
    std::vector<int> seen_slot(std::size_t(ns), 0);
    std::vector<int> pids;
    for (int pass = 0; pass < 2; ++pass) {
      const long e0 = pass ? post_start_[r] : fused_start_[r], e1 = pass ? post_end_[r] : row_end_[r];
      long cur = -1;
      int last_x = -1;
      for (long e = e0; e < e1; ++e) {
        const long k = ent_slot_[e] - s0;
        if (k < 0 || k >= ns || slot_pid_[std::size_t(ent_slot_[e])] != ent_pid_[e]) return false;
        const bool first = ent_mask_[e] & kFirstInSlot;
        if (first != (k != cur)) return false;  // flagged exactly where a slot starts
        if (first) {
          if (seen_slot[std::size_t(k)]++) return false;  // a slot in one run
          pids.push_back(ent_pid_[e]);
          cur = k;
        } else if (ent_x_[e] <= last_x) {
          return false;  // x ascending within a slot
        }
        last_x = ent_x_[e];
      }
    }
    for (long k = 0; k < ns; ++k)
      if (!seen_slot[std::size_t(k)]) return false;  // no empty slot
    std::sort(pids.begin(), pids.end());
    if (std::adjacent_find(pids.begin(), pids.end()) != pids.end()) return false;  // one slot per particle
    for (long k = s0 + ns; k < row_slot_start_[r + 1]; ++k)
      if (slot_pid_[std::size_t(k)] != -1) return false;  // unused room
  }
  // each particle's slot list: exactly its slots, ascending (the reduction's order)
  const std::size_t n = p_.size();
  if (slot_start_.size() != n + 1) return false;
  std::vector<std::vector<int>> expect(n);
  for (long k = 0; k < long(slot_pid_.size()); ++k)
    if (slot_pid_[k] >= 0) expect[std::size_t(slot_pid_[k])].push_back(int(k));
  for (std::size_t i = 0; i < n; ++i)
    if (!std::equal(expect[i].begin(), expect[i].end(), slot_order_.begin() + slot_start_[i],
                    slot_order_.begin() + slot_start_[i + 1]))
      return false;
  return true;
}

template <class T>
long ParticleCoupling<T>::post_entries() const {
  long n = 0;
  for (std::size_t r = 0; r + 1 < post_start_.size(); ++r) n += post_end_[r] - post_start_[r];
  return n;
}

template <class T>
long ParticleCoupling<T>::fused_entries() const {
  long n = 0;
  for (std::size_t r = 0; r + 1 < fused_start_.size(); ++r) n += row_end_[r] - fused_start_[r];
  return n;
}

template <class T>
long ParticleCoupling<T>::fused_links() const {
  long n = 0;
  for (std::size_t r = 0; r + 1 < fused_start_.size(); ++r)
    for (long e = fused_start_[r]; e < row_end_[r]; ++e) n += __builtin_popcount(ent_mask_[e] & ~kFirstInSlot);
  return n;
}

template <class T>
typename ParticleCoupling<T>::State ParticleCoupling<T>::state() const {
  State s;
  s.owner = owner_;
  s.prev_f = prev_f_;
  s.prev_t = prev_t_;
  for (const auto& a : prev_s_) s.prev_s.insert(s.prev_s.end(), a.begin(), a.end());
  s.have_prev = have_prev_;
  s.mapped = mapped_;
  s.since_map = since_map_;
  s.moved = moved_;
  return s;
}

template <class T>
void ParticleCoupling<T>::restore(const State& s) {
  if (s.owner.size() != owner_.size())
    throw std::runtime_error("checkpoint: the owner map does not match this grid");
  owner_ = s.owner;
  owner_prev_ = owner_;  // the previous map of the next remap
  prev_f_ = s.prev_f;
  prev_t_ = s.prev_t;
  prev_s_.assign(s.prev_s.size() / 9, {});
  for (std::size_t i = 0; i < prev_s_.size(); ++i)
    for (int k = 0; k < 9; ++k) prev_s_[i][k] = s.prev_s[9 * i + k];
  have_prev_ = s.have_prev;
  mapped_ = s.mapped;
  since_map_ = s.since_map;
  moved_ = s.moved;
  // The next step either remaps (owner_ becomes the previous map, as it was) or
  // rebuilds the links of owner_ first; either way the per-row link state is
  // rebuilt whole (it belongs to the map before the restore).
  need_links_ = mapped_;
  links_threads_ = 0;
  covered_valid_ = false;  // covered_ belongs to the map before the restore
}

template class ParticleCoupling<double>;
template class ParticleCoupling<float>;

}  // namespace lbdem
