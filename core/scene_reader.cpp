#include "core/scene_reader.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <limits>

namespace lbdem {

namespace {
std::string range_text(double lo, double hi, bool lo_open, bool hi_open, const char* unit) {
  auto num = [](double v) {
    if (std::isinf(v)) return std::string(v > 0 ? "inf" : "-inf");
    return fmt::format("{:g}", v);
  };
  std::string u = unit && *unit ? std::string(" ") + unit : "";
  return fmt::format("{}{}, {}{}{}", lo_open ? "(" : "[", num(lo), num(hi), hi_open ? ")" : "]", u);
}

void insert_at(toml::table& root, const std::string& key, toml::node&& value) {
  toml::table* t = &root;
  size_t start = 0;
  for (size_t dot; (dot = key.find('.', start)) != std::string::npos; start = dot + 1) {
    const std::string part = key.substr(start, dot - start);
    auto* sub = t->get(part);
    if (!sub) sub = t->insert(part, toml::table{}).first->second.as_table();
    if (!sub->is_table())
      throw SceneError(fmt::format("--set {}: '{}' is not a table", key, part));
    t = sub->as_table();
  }
  t->insert_or_assign(key.substr(start), std::move(value));
}

void collect_leaves(const toml::table& t, const std::string& prefix, std::vector<std::string>& out) {
  for (auto&& [k, v] : t) {
    const std::string name = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (v.is_table()) collect_leaves(*v.as_table(), name, out);
    else out.push_back(name);
  }
}
}  // namespace

SceneReader::SceneReader(const std::string& path, const std::vector<std::string>& overrides)
    : path_(path) {
  if (!std::ifstream(path))
    throw SceneError(fmt::format("cannot read scene file '{}': no such file or not readable", path));
  try {
    tbl_ = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw SceneError(fmt::format("{}:{}:{}: TOML syntax error: {}", path, e.source().begin.line,
                                 e.source().begin.column, e.description()));
  } catch (const std::exception& e) {
    throw SceneError(fmt::format("cannot read scene file '{}': {}", path, e.what()));
  }
  for (const auto& ov : overrides) {
    const auto eq = ov.find('=');
    if (eq == std::string::npos || eq == 0)
      throw SceneError(fmt::format("--set '{}': expected key=value, e.g. --set run.strain=0.05", ov));
    const std::string key = ov.substr(0, eq), val = ov.substr(eq + 1);
    toml::node_view<toml::node> parsed;
    toml::table tmp;
    try {
      tmp = toml::parse("v = " + val);
    } catch (const toml::parse_error&) {
      tmp = toml::table{};
      tmp.insert("v", val);  // a bare word is a string: --set lattice.precision=float
    }
    insert_at(tbl_, key, std::move(*tmp.get("v")));
    overridden_.insert(key);
  }
}

std::string SceneReader::origin(const std::string& key) const {
  return overridden_.count(key) ? " (from --set)" : (path_.empty() ? "" : " in " + path_);
}

std::vector<SceneReader> SceneReader::tables(const std::string& key) {
  std::vector<SceneReader> out;
  const toml::node* n = find(key);
  if (!n) return out;
  const toml::array* a = n->as_array();
  if (!a || !a->is_array_of_tables())
    throw SceneError(fmt::format("{}{} must be an array of tables ([[{}]] entries)", name(key), origin(key), name(key)));
  for (size_t i = 0; i < a->size(); ++i)
    out.emplace_back(*a->get(i)->as_table(), fmt::format("{}[{}]", name(key), i), path_);
  return out;
}

bool SceneReader::has(const std::string& key) const {
  return tbl_.at_path(key).node() != nullptr;
}

const toml::node* SceneReader::find(const std::string& key) {
  used_.insert(key);
  return tbl_.at_path(key).node();
}

double SceneReader::check_range(const std::string& key, double v, double lo, double hi,
                                bool lo_open, bool hi_open, const char* unit) const {
  const bool ok = std::isfinite(v) && (lo_open ? v > lo : v >= lo) && (hi_open ? v < hi : v <= hi);
  if (!ok)
    throw SceneError(fmt::format("{} = {:g}{} is out of range; allowed range {}", name(key), v, origin(key),
                                 range_text(lo, hi, lo_open, hi_open, unit)));
  return v;
}

double SceneReader::number(const std::string& key, double def, double lo, double hi, bool lo_open,
                           bool hi_open, const char* unit) {
  const toml::node* n = find(key);
  if (!n) return def;
  if (!n->is_number())
    throw SceneError(fmt::format("{}{} must be a number, got {}", name(key), origin(key),
                                 toml::impl::node_type_friendly_names[size_t(n->type())]));
  return check_range(key, n->value<double>().value(), lo, hi, lo_open, hi_open, unit);
}

double SceneReader::number_required(const std::string& key, double lo, double hi, bool lo_open,
                                    bool hi_open, const char* unit) {
  if (!has(key))
    throw SceneError(fmt::format("missing key {}{}; allowed range {}", name(key),
                                 path_.empty() ? "" : " in " + path_,
                                 range_text(lo, hi, lo_open, hi_open, unit)));
  return number(key, 0, lo, hi, lo_open, hi_open, unit);
}

long SceneReader::integer(const std::string& key, long def, long lo, long hi) {
  const toml::node* n = find(key);
  if (!n) return def;
  if (!n->is_integer())
    throw SceneError(fmt::format("{}{} must be an integer", name(key), origin(key)));
  const long v = n->value<long>().value();
  if (v < lo || v > hi)
    throw SceneError(fmt::format("{} = {}{} is out of range; allowed range [{}, {}]", name(key), v,
                                 origin(key), lo, hi));
  return v;
}

bool SceneReader::boolean(const std::string& key, bool def) {
  const toml::node* n = find(key);
  if (!n) return def;
  if (!n->is_boolean())
    throw SceneError(fmt::format("{}{} must be true or false", name(key), origin(key)));
  return n->value<bool>().value();
}

std::string SceneReader::text(const std::string& key, const std::string& def) {
  const toml::node* n = find(key);
  if (!n) return def;
  if (!n->is_string()) throw SceneError(fmt::format("{}{} must be a string", name(key), origin(key)));
  return n->value<std::string>().value();
}

std::string SceneReader::choice(const std::string& key, const std::string& def,
                                const std::vector<std::string>& allowed) {
  const std::string v = text(key, def);
  for (const auto& a : allowed)
    if (a == v) return v;
  throw SceneError(fmt::format("{} = \"{}\"{} is not allowed; allowed values: {}", name(key), v,
                               origin(key), fmt::join(allowed, ", ")));
}

std::array<double, 3> SceneReader::vec3_required(const std::string& key, double lo, double hi,
                                                 bool lo_open, const char* unit) {
  const toml::node* n = find(key);
  if (!n) throw SceneError(fmt::format("missing key {}{}: expected [x, y, z] in {}", name(key),
                                       path_.empty() ? "" : " in " + path_, unit));
  const toml::array* a = n->as_array();
  if (!a || a->size() != 3)
    throw SceneError(fmt::format("{}{} must be an array of 3 numbers [x, y, z] in {}", name(key),
                                 origin(key), unit));
  std::array<double, 3> v{};
  for (int i = 0; i < 3; ++i) {
    const toml::node* e = a->get(i);
    if (!e->is_number())
      throw SceneError(fmt::format("{}[{}]{} must be a number", name(key), i, origin(key)));
    v[i] = check_range(fmt::format("{}[{}]", key, i), e->value<double>().value(), lo, hi, lo_open,
                       false, unit);
  }
  return v;
}

void SceneReader::reject_unknown() const {
  std::vector<std::string> leaves;
  collect_leaves(tbl_, "", leaves);
  for (const auto& k : leaves)
    if (!used_.count(k))
      throw SceneError(fmt::format("unknown key {}{}; see scenes/README.md for the keys a scene accepts",
                                   name(k), origin(k)));
}

}  // namespace lbdem
