// Random suspensions: scene -> packing spec, packing -> particle snapshot (SI,
// the shared HDF5 layout) -> particle store (lattice units), scene -> DEM
// parameters, and the `lbdem pack` job.
#pragma once

#include <string>

#include "core/channel_run.hpp"
#include "core/dem.hpp"
#include "core/io_hdf5.hpp"
#include "core/packing.hpp"
#include "core/particles.hpp"
#include "core/scene.hpp"

namespace lbdem {

PackingSpec packing_spec(const Scene& s, const LatticeUnits& u);  // lattice units
ParticleSnapshot packing_snapshot(const PackingResult& r, const PackingSpec& sp, const LatticeUnits& u);
// Appends the snapshot's particles (SI) to p (lattice units); checks the box.
void add_particles(Particles& p, const ParticleSnapshot& s, const LatticeUnits& u, double density_ratio,
                   const std::string& source);
DemParams dem_params(const Scene& s, const LatticeUnits& u);
// Packs the scene's suspension, prints a report; throws on failure when required.
PackingResult pack_scene(const Scene& s, const LatticeUnits& u, bool verbose);
// lbdem pack: OUTDIR/summary.json and OUTDIR/packing.h5. Exit 0, or 3 when the
// target volume fraction was not reached.
int run_pack(const Scene& s, const RunOptions& opt);

}  // namespace lbdem
