// Validated access to a TOML scene: every read names its key, type and allowed
// range; whatever the scene holds that nobody read is reported as unknown.
// `--set key=value` overrides are merged in before reading.
#pragma once

#include <array>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace lbdem {

struct SceneError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class SceneReader {
 public:
  SceneReader(const std::string& path, const std::vector<std::string>& overrides);
  // A sub-table (an element of an array of tables); errors name `prefix.key`.
  SceneReader(toml::table t, std::string prefix, std::string path)
      : tbl_(std::move(t)), path_(std::move(path)), prefix_(std::move(prefix)) {}
  // Elements of an array of tables ([[key]]), each as its own reader.
  std::vector<SceneReader> tables(const std::string& key);

  bool has(const std::string& key) const;
  // Numbers: [lo, hi] closed unless the open flags say otherwise.
  double number(const std::string& key, double def, double lo, double hi, bool lo_open = false,
                bool hi_open = false, const char* unit = "");
  double number_required(const std::string& key, double lo, double hi, bool lo_open = false,
                         bool hi_open = false, const char* unit = "");
  long integer(const std::string& key, long def, long lo, long hi);
  bool boolean(const std::string& key, bool def);
  std::string choice(const std::string& key, const std::string& def,
                     const std::vector<std::string>& allowed);
  std::string text(const std::string& key, const std::string& def);
  std::array<double, 3> vec3_required(const std::string& key, double lo, double hi, bool lo_open,
                                      const char* unit);
  // Throws SceneError naming the first key that was never read.
  void reject_unknown() const;
  const toml::table& table() const { return tbl_; }
  const std::string& path() const { return path_; }

 private:
  const toml::node* find(const std::string& key);
  double check_range(const std::string& key, double v, double lo, double hi, bool lo_open,
                     bool hi_open, const char* unit) const;
  std::string origin(const std::string& key) const;

  toml::table tbl_;
  std::string path_;
  std::string name(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  std::set<std::string> used_, overridden_;
  std::string prefix_;
};

}  // namespace lbdem
