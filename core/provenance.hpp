// Build provenance for summaries and reports.
#pragma once

namespace lbdem {
const char* build_commit();   // git commit (with -dirty for local changes)
const char* build_flags();    // build type and compile flags
inline const char* build_compiler() { return __VERSION__; }
}  // namespace lbdem
