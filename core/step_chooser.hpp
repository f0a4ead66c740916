// Chooses, while a particle-free run goes, between two single AA steps and
// Fluid::step_pair (both steps in one sweep). The two give the same bits
// (test StepPair.SameBitsAsTwoSteps), so the choice changes only the speed, and
// which is faster depends on the machine's balance of memory bandwidth and
// core speed at the time: on this VM the pair read 1.46-1.61x the single steps
// in one hour and 0.85-0.89x in another (perf-reports/2026-12-24-session24-*.md).
//
// Auto: trial rounds of (two single steps, one pair) interleaved, so that drift
// hits both alike; after `rounds` of them the faster goes on for `period` steps,
// then the trial repeats. Faster: by the fastest round of each kind, so that one
// round slowed by something else (the first sweeps after a run's sample, or after
// the start, read slower on the development VM; another process) does not decide
// (perf-reports/2026-12-25-session34-ceiling-14-arrays.md). On / Off: always the
// pair / always single steps.
#pragma once

#include <chrono>
#include <string>

namespace lbdem {

class StepChooser {
 public:
  enum class Mode { Auto, On, Off };
  static Mode parse(const std::string& s) { return s == "on" ? Mode::On : s == "off" ? Mode::Off : Mode::Auto; }

  explicit StepChooser(Mode m, long period = 4000, int rounds = 4) : mode_(m), period_(period), rounds_(rounds) {}

  // For a place where a pair may run: whether to take it (else two single steps).
  bool want_pair() const {
    if (mode_ != Mode::Auto) return mode_ == Mode::On;
    if (left_ > 0) return pair_wins_;
    return trial_pair_next_;
  }
  // After those two steps ran as chosen by want_pair(), taking `seconds` in all.
  void record(bool pair, double seconds) {
    if (pair) pair_steps_ += 2; else single_steps_ += 2;
    if (mode_ != Mode::Auto) return;
    if (left_ > 0) {
      left_ -= 2;
      return;
    }
    double& best = pair ? t_pair_ : t_single_;
    if (best < 0 || seconds < best) best = seconds;
    trial_pair_next_ = !trial_pair_next_;
    if (pair && ++round_ >= rounds_) {  // a round ends with its pair
      pair_wins_ = t_pair_ < t_single_;
      last_ratio_ = t_pair_ > 0 ? t_single_ / t_pair_ : 0;
      ++trials_;
      round_ = 0;
      t_pair_ = t_single_ = -1;
      left_ = period_;
    }
  }
  // Two steps of `fl` (a Fluid) as chosen, timed and recorded.
  template <class F>
  void two_steps(F& fl) {
    const bool pair = want_pair();
    const auto t0 = std::chrono::steady_clock::now();
    if (pair) {
      fl.step_pair();
    } else {
      fl.step();
      fl.step();
    }
    record(pair, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  Mode mode() const { return mode_; }
  long pair_steps() const { return pair_steps_; }      // steps taken as pairs
  long single_steps() const { return single_steps_; }  // steps taken singly at pair places
  double last_ratio() const { return last_ratio_; }    // last trial: single time / pair time (0: none yet)
  int trials() const { return trials_; }

 private:
  Mode mode_;
  long period_;
  int rounds_;
  long left_ = 0;  // steps still to go with the last trial's winner
  bool pair_wins_ = true, trial_pair_next_ = false;
  int round_ = 0, trials_ = 0;
  double t_pair_ = -1, t_single_ = -1, last_ratio_ = 0;  // fastest round of each kind in the trial (-1: none yet)
  long pair_steps_ = 0, single_steps_ = 0;
};

}  // namespace lbdem
