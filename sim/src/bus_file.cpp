// The bus file reader, see bus_file.hpp and docs/bus-file.md. yaml-cpp gives
// the document tree and the position of every node (Node::Mark(), 0-based);
// every value is read from its scalar text here, not through yaml-cpp's
// conversions (which throw, and accept YAML 1.1 forms such as `yes` or `010`
// that would surprise), so each error says what was expected and what was
// written, where. `defaults:` is a second layer under every node: a key is
// looked up in the node first, then in the defaults (nested maps key by key,
// `sdo:` lists concatenated, defaults first); a value that came from the
// defaults is reported at its place there, under its `defaults.` key.
#include "osftde/sim/bus_file.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <utility>

#include <yaml-cpp/yaml.h>

#include "osftde/hal/canopen/bus_load.hpp"
#include "osftde/hal/canopen/cia402.hpp"
#include "osftde/hal/canopen/objects.hpp"
#include "osftde/hal/canopen/pdo.hpp"

namespace osftde::sim {
namespace {

namespace fs = std::filesystem;
namespace co = hal::canopen;

// The firmware's range of control periods (targets/firmware: --period).
constexpr double kMinPeriod = 1e-4, kMaxPeriod = 1e-2;
// CiA 301's bit rates [bit/s].
constexpr double kBitrates[] = {10e3, 20e3, 50e3, 125e3, 250e3, 500e3, 800e3, 1e6};
// The most nodes a file may carry: the master's and the joint map's limits.
constexpr int kMaxNodes = co::kMaxDrives < kMaxRobotJoints ? co::kMaxDrives : kMaxRobotJoints;
constexpr std::size_t kMaxIfaceName = 15;  // IFNAMSIZ - 1

// The shortest text that reads back as the same double, without an exponent
// where %g allows one (500000, not 5e+05).
std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string best = buf;
  auto better = [&](const std::string& s) {
    const bool e = s.find('e') != std::string::npos, be = best.find('e') != std::string::npos;
    return e != be ? !e : s.size() < best.size();
  };
  for (int p = 1; p <= 17; ++p) {
    char s[40];
    std::snprintf(s, sizeof s, "%.*g", p, v);
    if (std::strtod(s, nullptr) == v && better(s)) best = s;
  }
  return best;
}

std::string hex4(std::uint32_t v) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%04X", static_cast<unsigned>(v));
  return buf;
}

int edit_distance(const std::string& a, const std::string& b) {
  std::vector<int> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = static_cast<int>(j);
  for (std::size_t i = 1; i <= a.size(); ++i) {
    int diag = row[0];
    row[0] = static_cast<int>(i);
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const int up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diag = up;
    }
  }
  return row[b.size()];
}

// A value found under a key: the node, where to point at it, its key path.
// yaml-cpp's Node has reference semantics: `a = b` on a bound node rebinds
// the node object *inside the document* (it would rewrite the tree), so these
// holders assign with Node::reset, which only rebinds the handle.
struct Val {
  YAML::Node node;
  YAML::Mark mark;
  std::string path;
  bool found = false;

  Val() = default;
  Val(const YAML::Node& n, const YAML::Mark& m, std::string p, bool f) : node(n), mark(m), path(std::move(p)), found(f) {}
  Val(const Val&) = default;
  Val& operator=(const Val& o) {
    node.reset(o.node);
    mark = o.mark;
    path = o.path;
    found = o.found;
    return *this;
  }
};

// One level of lookup: a map (may be undefined: nothing at this layer) and its path.
struct Layer {
  YAML::Node map;
  std::string path;

  Layer(const YAML::Node& m, std::string p) : map(m), path(std::move(p)) {}
  Layer(const Layer&) = default;
  Layer& operator=(const Layer& o) {
    map.reset(o.map);
    path = o.path;
    return *this;
  }
};
using Layers = std::vector<Layer>;

std::string join_path(const std::string& prefix, const std::string& key) {
  return prefix.empty() ? key : prefix + "." + key;
}

bool plain_scalar(const YAML::Node& n) { return n.IsScalar() && n.Tag() != "!"; }

// Integer text: [+-] then decimal digits, 0x hex or 0o octal (YAML 1.2 core).
bool parse_int(const std::string& s, std::int64_t& out) {
  std::size_t i = 0;
  bool neg = false;
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) neg = s[i++] == '-';
  int base = 10;
  if (s.size() - i > 2 && s[i] == '0' && (s[i + 1] == 'x' || s[i + 1] == 'X')) {
    base = 16;
    i += 2;
  } else if (s.size() - i > 2 && s[i] == '0' && s[i + 1] == 'o') {
    base = 8;
    i += 2;
  }
  if (i >= s.size()) return false;
  unsigned long long v = 0;
  for (; i < s.size(); ++i) {
    const char c = s[i];
    int d = -1;
    if (c >= '0' && c <= '9') d = c - '0';
    else if (base == 16 && c >= 'a' && c <= 'f') d = c - 'a' + 10;
    else if (base == 16 && c >= 'A' && c <= 'F') d = c - 'A' + 10;
    if (d < 0 || d >= base) return false;
    if (v > (std::numeric_limits<unsigned long long>::max() - static_cast<unsigned>(d)) / static_cast<unsigned>(base))
      return false;
    v = v * static_cast<unsigned>(base) + static_cast<unsigned>(d);
  }
  if (v > static_cast<unsigned long long>(std::numeric_limits<std::int64_t>::max())) return false;
  out = neg ? -static_cast<std::int64_t>(v) : static_cast<std::int64_t>(v);
  return true;
}

// Float text: a YAML 1.2 core float or integer, .inf, -.inf, .nan.
bool parse_double(const std::string& s, double& out) {
  std::string t = s;
  bool neg = false;
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) {
    neg = t[0] == '-';
    t = t.substr(1);
  }
  if (t == ".inf" || t == ".Inf" || t == ".INF") {
    out = neg ? -std::numeric_limits<double>::infinity() : std::numeric_limits<double>::infinity();
    return true;
  }
  if (t == ".nan" || t == ".NaN" || t == ".NAN") {
    out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  std::int64_t i = 0;
  if (parse_int(s, i)) {
    out = static_cast<double>(i);
    return true;
  }
  if (t.empty() || t.find_first_not_of("0123456789.eE+-") != std::string::npos) return false;
  if (!(std::isdigit(static_cast<unsigned char>(t[0])) || (t[0] == '.' && t.size() > 1 && std::isdigit(static_cast<unsigned char>(t[1])))))
    return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size()) return false;
  out = v;
  return true;
}

// What a node is, for "got ..." in messages.
std::string describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a mapping";
  if (n.Tag() == "!") return "the string '" + n.Scalar() + "'";
  double d = 0;
  if (parse_double(n.Scalar(), d)) return n.Scalar();
  return "'" + n.Scalar() + "'";
}

const char* const kTopKeys[] = {"master", "defaults", "nodes"};
const char* const kMasterKeys[] = {"node_id", "sync_period", "bitrate", "heartbeat_producer", "heartbeat_timeout",
                                   "drive_heartbeat_producer", "drive_heartbeat_consumer", "rpdo_timeout",
                                   "sdo_timeout", "boot_timeout", "quick_stop_option", "abort_connection_option",
                                   "buses"};
const char* const kNodeKeys[] = {"node_id", "bus", "eds", "sign", "gear_ratio", "counts_per_turn", "rated_torque",
                                 "max_torque", "limits", "option_codes", "sdo", "rpdo", "tpdo"};
const char* const kLimitKeys[] = {"max_current", "max_motor_speed", "quick_stop_deceleration", "torque_slope",
                                  "position_min", "position_max"};
const char* const kOptionKeys[] = {"shutdown", "disable_operation", "halt", "fault_reaction"};
const char* const kSdoKeys[] = {"index", "sub_index", "value", "type"};
const char* const kPdoKeys[] = {"enabled", "cob_id", "transmission", "mapping"};
const char* const kEntryKeys[] = {"index", "sub_index"};

template <std::size_t N>
std::vector<std::string> keys(const char* const (&k)[N]) {
  return std::vector<std::string>(k, k + N);
}

// ros2_canopen's keys that have no counterpart here, or another name.
const std::pair<const char*, const char*> kRos2CanopenKeys[] = {
    {"options", "ros2_canopen's options: nothing is generated at run time here"},
    {"baud_rate", "did you mean 'bitrate'? it is in bit/s, ros2_canopen's baud_rate in kbit/s"},
    {"dcf", "did you mean 'eds'? the drive's EDS; the master writes its own configuration"},
    {"dcf_path", "no counterpart: nothing is generated at run time here"},
    {"driver", "no counterpart: the master and its CiA 402 driver are this firmware's"},
    {"package", "no counterpart: the master and its CiA 402 driver are this firmware's"},
    {"heartbeat_consumer", "did you mean 'heartbeat_timeout' (master) or 'drive_heartbeat_consumer'? times in ms"},
};

// Objects the master writes itself: an `sdo:` entry must not fight it.
struct Reserved {
  std::uint16_t first, last;
  const char* owner;
};
constexpr Reserved kReserved[] = {
    {0x1016, 0x1016, "master.drive_heartbeat_consumer"},
    {0x1017, 0x1017, "master.drive_heartbeat_producer"},
    {0x1400, 0x15FF, "rpdo (RPDO communication, fixed by the master)"},
    {0x1600, 0x17FF, "rpdo (RPDO mapping, fixed by the master)"},
    {0x1800, 0x19FF, "tpdo (TPDO communication, fixed by the master)"},
    {0x1A00, 0x1BFF, "tpdo (TPDO mapping, fixed by the master)"},
    {0x6007, 0x6007, "master.abort_connection_option"},
    {0x6040, 0x6040, "the RPDO (controlword)"},
    {0x605A, 0x605A, "master.quick_stop_option"},
    {0x605B, 0x605B, "option_codes.shutdown"},
    {0x605C, 0x605C, "option_codes.disable_operation"},
    {0x605D, 0x605D, "option_codes.halt"},
    {0x605E, 0x605E, "option_codes.fault_reaction"},
    {0x6060, 0x6060, "the master (mode 10, cyclic synchronous torque)"},
    {0x6071, 0x6071, "the RPDO (target torque)"},
    {0x6072, 0x6072, "max_torque"},
    {0x6073, 0x6073, "limits.max_current"},
    {0x607D, 0x607D, "limits.position_min / limits.position_max"},
    {0x6080, 0x6080, "limits.max_motor_speed"},
    {0x6085, 0x6085, "limits.quick_stop_deceleration"},
    {0x6087, 0x6087, "limits.torque_slope"},
    {0x60C2, 0x60C2, "master.sync_period"},
};

struct SdoType {
  const char* name;
  const char* cia_name;
  std::uint8_t size;
  bool is_signed;
};
constexpr SdoType kSdoTypes[] = {
    {"u8", "UNSIGNED8", 1, false},  {"i8", "INTEGER8", 1, true},   {"u16", "UNSIGNED16", 2, false},
    {"i16", "INTEGER16", 2, true},  {"u32", "UNSIGNED32", 4, false}, {"i32", "INTEGER32", 4, true},
};

class Reader {
 public:
  Reader(std::string source, fs::path base_dir) : source_(std::move(source)), base_dir_(std::move(base_dir)) {}

  Expected<BusFile> read(const std::string& text) {
    Expected<BusFile> out;
    try {
      std::vector<YAML::Node> docs = YAML::LoadAll(text);
      if (docs.size() > 1) {
        error(docs[1].Mark(), "", "one YAML document per bus file (a second one starts here)");
      } else if (docs.empty() || docs[0].IsNull() || !docs[0].IsDefined()) {
        error_at(YAML::Mark(), "empty bus file: it needs `master:` and `nodes:` (docs/bus-file.md)");
      } else {
        read_document(docs[0]);
      }
    } catch (const YAML::Exception& e) {
      error_at(e.mark, "YAML: " + e.msg);
    } catch (const std::exception& e) {
      error_at(YAML::Mark(), std::string("unexpected error while reading: ") + e.what());
    } catch (...) {
      error_at(YAML::Mark(), "unexpected error while reading");
    }
    // In file order.
    std::stable_sort(errors_.begin(), errors_.end(), [](const Error& a, const Error& b) {
      return a.line != b.line ? a.line < b.line : a.column < b.column;
    });
    for (const Error& e : errors_) out.error += (out.error.empty() ? "" : "\n") + e.text;
    if (out.error.empty()) out.value = std::move(file_);
    return out;
  }

 private:
  // ------------------------------------------------------------------ messages

  std::string where(const YAML::Mark& m) const {
    if (m.is_null() || m.line < 0) return source_ + ":1:1";
    return source_ + ":" + std::to_string(m.line + 1) + ":" + std::to_string(m.column + 1);
  }
  void error_at(const YAML::Mark& m, const std::string& what) { add(m, where(m) + ": " + what); }
  void error(const YAML::Mark& m, const std::string& path, const std::string& what) {
    add(m, where(m) + ": " + (path.empty() ? "" : "key '" + path + "': ") + what);
  }
  void error(const Val& v, const std::string& what) { error(v.mark, v.path, what); }
  // Each message once (a value from `defaults:` is checked for every node).
  void add(const YAML::Mark& m, const std::string& e) {
    for (const Error& x : errors_)
      if (x.text == e) return;
    errors_.push_back({m.is_null() || m.line < 0 ? -1 : m.line, m.column, e});
  }

  // ------------------------------------------------------------------ structure

  static YAML::Mark mark_of(const YAML::Node& value, const YAML::Node& key) {
    // A null value's mark is where the next token starts (the next line): point at the key.
    if (!value.IsDefined() || value.IsNull() || value.Mark().line < 0) return key.Mark();
    return value.Mark();
  }

  // Each key of `map` once, known; reports unknown and duplicate keys.
  // `allowed` null: any name (only duplicates and non-scalar keys are errors).
  void check_keys(const YAML::Node& map, const std::string& path, const std::vector<std::string>* allowed,
                  const char* forbidden = nullptr, const char* forbidden_why = nullptr) {
    if (!map.IsDefined() || !map.IsMap()) return;
    std::map<std::string, int> seen;
    for (auto it = map.begin(); it != map.end(); ++it) {
      const YAML::Node k = it->first;  // a copy: it-> is a proxy that ends with the statement
      if (!k.IsScalar()) {
        error(k.Mark(), path, "a key must be a plain name (got " + describe(k) + ")");
        continue;
      }
      const std::string name = k.Scalar();
      const std::string kp = join_path(path, name);
      const auto dup = seen.find(name);
      if (dup != seen.end()) {
        error(k.Mark(), kp, "duplicate key (first at line " + std::to_string(dup->second) + ")");
        continue;
      }
      seen[name] = k.Mark().line + 1;
      if (forbidden != nullptr && name == forbidden) {
        error(k.Mark(), kp, forbidden_why);
        continue;
      }
      if (allowed == nullptr || std::find(allowed->begin(), allowed->end(), name) != allowed->end()) continue;
      std::string list, guess;
      int best = 3;
      for (const std::string& a : *allowed) {
        list += (list.empty() ? "" : ", ") + a;
        int d = edit_distance(name, a);
        if (a.rfind(name, 0) == 0 || name.rfind(a, 0) == 0) d = std::min(d, 1);
        if (d < best) {
          best = d;
          guess = a;
        }
      }
      std::string hint = guess.empty() ? std::string() : " (did you mean '" + guess + "'?)";
      for (const auto& h : kRos2CanopenKeys)
        if (name == h.first) hint = std::string(" (") + h.second + ")";
      error(k.Mark(), kp, "unknown key" + hint + "; allowed here: " + list);
    }
  }

  void check_keys(const YAML::Node& map, const std::string& path, const std::vector<std::string>& allowed,
                  const char* forbidden = nullptr, const char* forbidden_why = nullptr) {
    check_keys(map, path, &allowed, forbidden, forbidden_why);
  }

  // The first layer that has `key`.
  static bool find(const Layers& layers, const std::string& key, Val& out) {
    for (const Layer& l : layers) {
      if (!l.map.IsDefined() || !l.map.IsMap()) continue;
      for (auto it = l.map.begin(); it != l.map.end(); ++it) {
        if (it->first.IsScalar() && it->first.Scalar() == key) {
          out = {it->second, mark_of(it->second, it->first), join_path(l.path, key), true};
          return true;
        }
      }
    }
    return false;
  }

  // The maps under `key` of every layer that has one (a null value: an empty map).
  Layers sub(const Layers& layers, const std::string& key) {
    Layers out;
    for (const Layer& l : layers) {
      Val v;
      if (!find({l}, key, v)) continue;
      if (v.node.IsNull()) continue;
      if (!v.node.IsMap()) {
        error(v, "must be a mapping (got " + describe(v.node) + ")");
        continue;
      }
      out.push_back({v.node, v.path});
    }
    return out;
  }

  // ------------------------------------------------------------------ typed values

  // An integer, whatever its range (reports a wrong type).
  bool int_value(const Val& v, std::int64_t& out) {
    if (!plain_scalar(v.node)) {
      error(v, "must be an integer (got " + describe(v.node) + ")");
      return false;
    }
    if (parse_int(v.node.Scalar(), out)) return true;
    double d = 0;
    if (parse_double(v.node.Scalar(), d) && std::isfinite(d) && std::fabs(d) < 9e18 && d == std::floor(d) &&
        v.node.Scalar().find_first_of("eE") != std::string::npos) {
      out = static_cast<std::int64_t>(d);  // 1e3: a whole number in exponent form
      return true;
    }
    error(v, "must be an integer (got " + v.node.Scalar() + ")");
    return false;
  }

  bool get_int(const Val& v, std::int64_t lo, std::int64_t hi, std::int64_t& out) {
    std::int64_t x = 0;
    if (!int_value(v, x)) return false;
    if (x < lo || x > hi) {
      error(v, "must be within " + std::to_string(lo) + ".." + std::to_string(hi) + " (got " + v.node.Scalar() + ")");
      return false;
    }
    out = x;
    return true;
  }

  bool get_double(const Val& v, double& out) {
    if (!plain_scalar(v.node) || !parse_double(v.node.Scalar(), out)) {
      error(v, "must be a number (got " + describe(v.node) + ")");
      return false;
    }
    return true;
  }

  bool get_finite(const Val& v, double& out) {
    if (!get_double(v, out)) return false;
    if (!std::isfinite(out)) {
      error(v, "must be a finite number (got " + v.node.Scalar() + ")");
      return false;
    }
    return true;
  }

  bool get_bool(const Val& v, bool& out) {
    static const char* const t[] = {"true", "True", "TRUE"};
    static const char* const f[] = {"false", "False", "FALSE"};
    if (plain_scalar(v.node)) {
      for (const char* s : t)
        if (v.node.Scalar() == s) return out = true, true;
      for (const char* s : f)
        if (v.node.Scalar() == s) return out = false, true;
    }
    error(v, "must be true or false (got " + describe(v.node) + ")");
    return false;
  }

  bool get_string(const Val& v, std::string& out) {
    if (!v.node.IsScalar() || v.node.Scalar().empty()) {
      error(v, "must be a name (got " + describe(v.node) + ")");
      return false;
    }
    out = v.node.Scalar();
    return true;
  }

  // Optional integer: absent keeps `out`.
  template <typename T>
  bool opt_int(const Layers& l, const char* key, std::int64_t lo, std::int64_t hi, T& out, Val* where_found = nullptr) {
    Val v;
    if (!find(l, key, v)) return true;
    std::int64_t x = 0;
    if (!get_int(v, lo, hi, x)) return false;
    out = static_cast<T>(x);
    if (where_found != nullptr) *where_found = v;
    return true;
  }
  template <typename T>
  bool opt_limit(const Layers& l, const char* key, std::int64_t lo, std::int64_t hi, std::optional<T>& out) {
    T x{};
    Val v;
    if (!find(l, key, v)) return true;
    if (!opt_int(l, key, lo, hi, x)) return false;
    out = x;
    return true;
  }

  bool require(const Layers& l, const char* key, const YAML::Mark& owner, const std::string& owner_path, Val& v) {
    if (find(l, key, v)) return true;
    error(owner, join_path(owner_path, key), "missing (required)");
    return false;
  }

  // ------------------------------------------------------------------ the document

  void read_document(const YAML::Node& doc) {
    if (!doc.IsMap()) {
      error_at(doc.Mark(), "a bus file is a mapping with `master:`, `nodes:` and optionally `defaults:` (got " +
                               describe(doc) + ")");
      return;
    }
    check_keys(doc, "", keys(kTopKeys));
    const Layers top{{doc, ""}};
    Val master;
    if (require(top, "master", doc.Mark(), "", master)) {
      if (master.node.IsMap()) read_master(master);
      else error(master, "must be a mapping (got " + describe(master.node) + ")");
    }
    Val defaults;
    YAML::Node defaults_map;
    if (find(top, "defaults", defaults)) {
      if (defaults.node.IsMap()) {
        defaults_map.reset(defaults.node);
        std::vector<std::string> allowed = keys(kNodeKeys);
        allowed.erase(std::find(allowed.begin(), allowed.end(), "node_id"));
        check_keys(defaults_map, "defaults", allowed, "node_id", "node_id cannot be a default: each node has its own");
      } else if (!defaults.node.IsNull()) {
        error(defaults, "must be a mapping (got " + describe(defaults.node) + ")");
      }
    }
    Val nodes;
    if (!require(top, "nodes", doc.Mark(), "", nodes)) return;
    if (!nodes.node.IsMap() || nodes.node.size() == 0) {
      error(nodes, "must be a mapping of joint name to drive, at least one (got " + describe(nodes.node) + ")");
      return;
    }
    read_nodes(nodes, defaults_map);
  }

  void read_master(const Val& mv) {
    check_keys(mv.node, "master", keys(kMasterKeys));
    const Layers l{{mv.node, "master"}};
    BusMaster& m = file_.master;
    opt_int(l, "node_id", 1, 127, m.node_id);

    Val v;
    if (require(l, "sync_period", mv.mark, "master", v)) {
      double p = 0;
      if (get_finite(v, p)) {
        if (p < kMinPeriod * (1 - 1e-12) || p > kMaxPeriod * (1 + 1e-12)) {
          error(v, "must be within 0.0001..0.01 s (got " + v.node.Scalar() + ")" +
                       (p >= 1 ? "; it is in seconds here (ros2_canopen's sync_period is in microseconds)" : ""));
        } else if (!expressible_as_60c2(p)) {
          error(v, "must be 1..255 x 10^-3, 10^-4, 10^-5 or 10^-6 s, as 0x60C2 (interpolation time period) states it "
                   "(got " + v.node.Scalar() + ")");
        } else {
          m.sync_period = p;
          period_ok_ = true;
        }
      }
    }
    if (find(l, "bitrate", v)) {
      double b = 0;
      if (get_finite(v, b)) {
        if (std::find(std::begin(kBitrates), std::end(kBitrates), b) == std::end(kBitrates))
          error(v, "must be a CiA 301 bit rate: 10000, 20000, 50000, 125000, 250000, 500000, 800000 or 1000000 bit/s "
                   "(got " + v.node.Scalar() + ")" + (b > 0 && b <= 1000 ? "; it is in bit/s here, not kbit/s" : ""));
        else m.bitrate = b;
      }
    }
    Val hp, ht, dhp, dhc, rt;
    bool ok = opt_int(l, "heartbeat_producer", 1, 65535, m.heartbeat_producer_ms, &hp);
    ok = opt_int(l, "heartbeat_timeout", 1, 65535, m.heartbeat_timeout_ms, &ht) && ok;
    ok = opt_int(l, "drive_heartbeat_producer", 1, 65535, m.drive_heartbeat_producer_ms, &dhp) && ok;
    ok = opt_int(l, "drive_heartbeat_consumer", 1, 65535, m.drive_heartbeat_consumer_ms, &dhc) && ok;
    ok = opt_int(l, "rpdo_timeout", 1, 65535, m.rpdo_timeout_ms, &rt) && ok;
    opt_int(l, "sdo_timeout", 1, 60000, m.sdo_timeout_ms);
    opt_int(l, "boot_timeout", 1, 600000, m.boot_timeout_ms);
    opt_int(l, "quick_stop_option", 0, 8, m.quick_stop_option);
    opt_int(l, "abort_connection_option", 0, 3, m.abort_connection_option);
    if (ok) {
      // A consumer time at or below its producer's period times out on every
      // heartbeat: reported at the consumer time if the file states it, else at the producer's.
      auto report = [&](const Val& a, const Val& b, const std::string& what) {
        const Val& at = a.found ? a : b;
        error(at.mark, at.path, what);
      };
      if (m.heartbeat_timeout_ms <= m.drive_heartbeat_producer_ms)
        report(ht, dhp, "the firmware's consumer time (heartbeat_timeout " + std::to_string(m.heartbeat_timeout_ms) +
                            " ms) must be longer than the drives' heartbeat period (drive_heartbeat_producer " +
                            std::to_string(m.drive_heartbeat_producer_ms) + " ms)");
      if (m.drive_heartbeat_consumer_ms <= m.heartbeat_producer_ms)
        report(dhc, hp, "the drives' consumer time (drive_heartbeat_consumer " +
                            std::to_string(m.drive_heartbeat_consumer_ms) +
                            " ms) must be longer than the firmware's heartbeat period (heartbeat_producer " +
                            std::to_string(m.heartbeat_producer_ms) + " ms)");
      if (period_ok_ && rt.found && m.rpdo_timeout_ms * 1e-3 <= m.sync_period)
        error(rt, "must be longer than the sync period (got " + std::to_string(m.rpdo_timeout_ms) + " ms)");
    }

    if (require(l, "buses", mv.mark, "master", v)) {
      if (!v.node.IsSequence() || v.node.size() == 0 || v.node.size() > static_cast<std::size_t>(co::kMaxBuses)) {
        error(v, "must be a list of 1.." + std::to_string(co::kMaxBuses) + " interface names, e.g. [vcan0, vcan1] (got " +
                     (v.node.IsSequence() ? std::to_string(v.node.size()) + " names" : describe(v.node)) + ")");
      } else {
        for (std::size_t i = 0; i < v.node.size(); ++i) {
          const YAML::Node b = v.node[i];
          const Val bv{b, mark_of(b, v.node), v.path + "[" + std::to_string(i) + "]", true};
          std::string name;
          if (!get_string(bv, name)) continue;
          if (name.size() > kMaxIfaceName) {
            error(bv, "an interface name has at most 15 characters (got '" + name + "')");
            continue;
          }
          if (std::find(m.buses.begin(), m.buses.end(), name) != m.buses.end()) {
            error(bv, "bus '" + name + "' is listed twice");
            continue;
          }
          m.buses.push_back(name);
          bus_marks_.push_back(bv);
        }
        buses_ok_ = m.buses.size() == v.node.size();
      }
    }
  }

  static bool expressible_as_60c2(double p) {
    const auto ns = static_cast<std::int64_t>(std::llround(p * 1e9));
    if (std::fabs(p * 1e9 - static_cast<double>(ns)) > 1e-3) return false;
    std::int64_t unit = hal::kNsPerMs;
    for (int e = -3; e >= -6; --e, unit /= 10)
      if (ns % unit == 0 && ns / unit >= 1 && ns / unit <= 255) return true;
    return false;
  }

  void read_nodes(const Val& nv, const YAML::Node& defaults) {
    check_keys(nv.node, "nodes", nullptr);  // every joint name is allowed, once
    std::set<std::string> names;
    int count = 0;
    for (auto it = nv.node.begin(); it != nv.node.end(); ++it) {
      if (!it->first.IsScalar()) continue;
      const std::string name = it->first.Scalar();
      if (!names.insert(name).second) continue;  // duplicate, reported
      ++count;
      count_ = count;
      if (count == kMaxNodes + 1)
        error(it->first.Mark(), "nodes." + name,
              std::to_string(nv.node.size()) + " nodes: at most " + std::to_string(kMaxNodes) +
                  " (sim::kMaxRobotJoints = " + std::to_string(kMaxRobotJoints) +
                  ", hal::canopen::kMaxDrives = " + std::to_string(co::kMaxDrives) + ")");
      read_node(name, it->first, it->second, defaults);
    }
    // Duplicate node ids per bus (among the nodes whose id and bus are valid).
    for (std::size_t i = 0; i < file_.nodes.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (node_id_marks_[i].found && node_id_marks_[j].found && bus_ok_[i] && bus_ok_[j] &&
            file_.nodes[i].channel.bus == file_.nodes[j].channel.bus &&
            file_.nodes[i].channel.node == file_.nodes[j].channel.node) {
          error(node_id_marks_[i], "node " + std::to_string(file_.nodes[i].channel.node) + " on bus '" +
                                       file_.nodes[i].bus + "' is already joint '" + file_.nodes[j].name + "' (line " +
                                       std::to_string(node_id_marks_[j].mark.line + 1) + ")");
          break;
        }
    // One TPDO1 layout for every drive.
    const Val* first_stated = nullptr;
    bool lean = true;
    for (std::size_t i = 0; i < file_.nodes.size(); ++i) {
      if (!tpdo1_[i].stated) continue;
      if (first_stated == nullptr) {
        first_stated = &tpdo1_[i].where;
        lean = tpdo1_[i].lean;
      } else if (tpdo1_[i].lean != lean) {
        error(tpdo1_[i].where, std::string("TPDO1 ") + (tpdo1_[i].lean ? "without" : "with") +
                                   " torque actual here, but " + (lean ? "without" : "with") + " it at '" +
                                   first_stated->path + "' (line " + std::to_string(first_stated->mark.line + 1) +
                                   "): the master maps TPDO1 the same way on every drive");
      }
    }
    file_.lean_tpdo1 = lean;
    // The worst-case bus load at this period (hal/canopen/bus_load.hpp, as the master checks it).
    if (!period_ok_ || !buses_ok_ || count_ > kMaxNodes) return;
    for (std::size_t b = 0; b < file_.master.buses.size(); ++b) {
      co::BusLoadInput in;
      for (std::size_t i = 0; i < file_.nodes.size(); ++i) in.nodes += bus_ok_[i] && file_.nodes[i].channel.bus == b;
      if (in.nodes == 0) continue;
      in.tpdo_bytes[0] = (lean ? co::kTpdo1Lean : co::kTpdo1Full).bytes();
      in.bitrate = file_.master.bitrate;
      in.period = file_.master.sync_period;
      in.heartbeat_period = file_.master.drive_heartbeat_producer_ms * 1e-3;
      const co::BusLoad load = co::bus_load(in);
      if (!load.fits()) {
        char buf[320];
        std::snprintf(buf, sizeof buf,
                      "bus '%s': %d drives need %d bits per cycle worst case, %.1f %% of what %.0f bit/s carries in "
                      "%s s; this bus allows %.0f Hz (a longer sync_period, fewer drives per bus%s)",
                      file_.master.buses[b].c_str(), in.nodes, load.bits_per_cycle, 100.0 * load.utilisation,
                      in.bitrate, num(in.period).c_str(), load.max_rate_hz,
                      lean ? "" : ", or TPDO1 without torque actual");
        error(bus_marks_[b], buf);
      }
    }
  }

  struct Tpdo1 {
    bool stated = false;
    bool lean = true;
    Val where;
  };

  void read_node(const std::string& name, const YAML::Node& key, const YAML::Node& value, const YAML::Node& defaults) {
    const std::string path = "nodes." + name;
    BusNode n;
    n.name = name;
    n.line = key.Mark().line + 1;
    YAML::Node map = value;
    if (!value.IsNull() && !value.IsMap()) {
      error(mark_of(value, key), path, "must be a mapping of the drive's keys (got " + describe(value) + ")");
      file_.nodes.push_back(std::move(n));
      node_id_marks_.emplace_back();
      bus_ok_.push_back(false);
      tpdo1_.emplace_back();
      return;
    }
    check_keys(map, path, keys(kNodeKeys));
    const Layers l{{map, path}, {defaults, "defaults"}};
    const YAML::Mark owner = key.Mark();
    Val v;
    Val id_where;
    co::JointChannel& c = n.channel;
    if (require(l, "node_id", owner, path, v)) {
      std::int64_t id = 0;
      if (get_int(v, 1, 127, id)) {
        c.node = static_cast<std::uint8_t>(id);
        id_where = v;
      }
    }

    const std::vector<std::string>& buses = file_.master.buses;
    bool bus_ok = false;
    if (find(l, "bus", v)) {
      std::string b;
      if (get_string(v, b)) {
        const auto at = std::find(buses.begin(), buses.end(), b);
        if (at == buses.end()) {
          std::string list;
          for (const std::string& x : buses) list += (list.empty() ? "" : ", ") + x;
          if (buses_ok_ || !buses.empty()) error(v, "bus '" + b + "' is not in master.buses [" + list + "]");
        } else {
          n.bus = b;
          c.bus = static_cast<std::uint8_t>(at - buses.begin());
          bus_ok = true;
        }
      }
    } else if (buses.size() == 1) {
      n.bus = buses[0];
      c.bus = 0;
      bus_ok = true;
    } else if (buses.size() > 1) {
      error(owner, path + ".bus", "missing (required: master.buses names more than one bus)");
    }

    if (require(l, "eds", owner, path, v)) {
      std::string e;
      if (get_string(v, e)) {
        n.eds = e;
        fs::path p(e);
        if (p.is_relative()) p = base_dir_ / p;
        p = p.lexically_normal();
        n.eds_path = p.string();
        std::error_code ec;
        if (!fs::exists(p, ec)) {
          error(v, "no such file '" + n.eds_path + "' (an EDS path is relative to the bus file's folder)");
        } else if (!fs::is_regular_file(p, ec)) {
          error(v, "'" + n.eds_path + "' is not a file");
        }
      }
    }

    if (find(l, "sign", v)) {
      std::int64_t s = 0;
      if (int_value(v, s)) {
        if (s != 1 && s != -1) error(v, "must be 1 or -1 (got " + v.node.Scalar() + "): the drive's direction relative to the joint");
        else c.sign = static_cast<std::int8_t>(s);
      }
    }

    if (require(l, "gear_ratio", owner, path, v)) {
      double g = 0;
      if (get_finite(v, g)) {
        if (!(g > 0)) error(v, "must be > 0 (got " + v.node.Scalar() + "): motor turns per joint turn");
        else c.gear_ratio = g;
      }
    }

    if (require(l, "counts_per_turn", owner, path, v)) {
      std::int64_t cpt = 0;
      if (int_value(v, cpt)) {
        if (cpt < 1)
          error(v, "must be >= 1 (got " + v.node.Scalar() + "): encoder increments per motor turn, 0x608F:1");
        else if (cpt > 4294967295LL)
          error(v, "must be at most 4294967295, 0x608F:1 is UNSIGNED32 (got " + v.node.Scalar() + ")");
        else c.counts_per_turn = static_cast<std::uint32_t>(cpt);
      }
    }

    if (require(l, "rated_torque", owner, path, v)) {
      double t = 0;
      if (get_finite(v, t)) {
        const double mnm = t * 1000.0;
        if (!(t > 0)) {
          error(v, "must be > 0 (got " + v.node.Scalar() + "): the motor's rated torque in N m, 0x6076");
        } else if (std::fabs(mnm - std::nearbyint(mnm)) > 1e-6 * std::max(1.0, mnm)) {
          char buf[32];
          std::snprintf(buf, sizeof buf, "%.6g", mnm);
          error(v, "must be a whole number of mN m, as 0x6076 states it (got " + v.node.Scalar() + " N m = " + buf +
                       " mN m)");
        } else if (mnm > 4294967295.0) {
          error(v, "must be at most 4294967.295 N m, 0x6076 in mN m is UNSIGNED32 (got " + v.node.Scalar() + ")");
        } else {
          c.rated_torque = std::nearbyint(mnm) / 1000.0;
        }
      }
    }

    if (require(l, "max_torque", owner, path, v)) {
      std::int64_t mt = 0;
      if (get_int(v, 1, 32767, mt)) c.max_torque_per_mille = static_cast<std::uint16_t>(mt);
    }

    read_limits(l, n);
    read_sdo(l, n);
    Tpdo1 t1;
    read_pdos(l, true, c.node, t1);
    read_pdos(l, false, c.node, t1);

    file_.nodes.push_back(std::move(n));
    node_id_marks_.push_back(id_where);
    bus_ok_.push_back(bus_ok);
    tpdo1_.push_back(t1);
  }

  void read_limits(const Layers& l, BusNode& n) {
    const Layers lim = sub(l, "limits");
    for (const Layer& x : lim) check_keys(x.map, x.path, keys(kLimitKeys));
    BusDriveLimits& d = n.limits;
    opt_limit(lim, "max_current", 1, 65535, d.max_current);
    opt_limit(lim, "max_motor_speed", 1, 4294967295LL, d.max_motor_speed);
    opt_limit(lim, "quick_stop_deceleration", 1, 4294967295LL, d.quick_stop_deceleration);
    opt_limit(lim, "torque_slope", 1, 4294967295LL, d.torque_slope);
    opt_limit(lim, "position_min", INT32_MIN, INT32_MAX, d.position_min);
    opt_limit(lim, "position_max", INT32_MIN, INT32_MAX, d.position_max);
    Val v;
    if (d.position_min && d.position_max && !(*d.position_min < *d.position_max) && find(lim, "position_max", v))
      error(v, "must be above limits.position_min (" + std::to_string(*d.position_min) + ") (got " +
                   v.node.Scalar() + ")");

    const Layers opt = sub(l, "option_codes");
    for (const Layer& x : opt) check_keys(x.map, x.path, keys(kOptionKeys));
    opt_limit(opt, "shutdown", 0, 1, d.shutdown_option);
    opt_limit(opt, "disable_operation", 0, 1, d.disable_operation_option);
    opt_limit(opt, "halt", 1, 4, d.halt_option);
    opt_limit(opt, "fault_reaction", 0, 4, d.fault_reaction_option);
  }

  void read_sdo(const Layers& l, BusNode& n) {
    // Defaults' writes first, then the node's.
    for (auto layer = l.rbegin(); layer != l.rend(); ++layer) {
      Val list;
      if (!find({*layer}, "sdo", list)) continue;
      if (list.node.IsNull()) continue;
      if (!list.node.IsSequence()) {
        error(list, "must be a list of {index, sub_index, value, type} (got " + describe(list.node) + ")");
        continue;
      }
      for (std::size_t i = 0; i < list.node.size(); ++i) {
        const YAML::Node e = list.node[i];
        const std::string ep = list.path + "[" + std::to_string(i) + "]";
        if (!e.IsMap()) {
          error(mark_of(e, list.node), ep, "must be a mapping {index, sub_index, value, type} (got " + describe(e) + ")");
          continue;
        }
        check_keys(e, ep, keys(kSdoKeys));
        const Layers el{{e, ep}};
        BusSdoWrite w;
        w.line = e.Mark().line + 1;
        bool ok = true;
        Val v;
        std::int64_t x = 0;
        if (require(el, "index", e.Mark(), ep, v)) {
          if (get_int(v, 0x1000, 0xFFFF, x)) {
            w.index = static_cast<std::uint16_t>(x);
            for (const Reserved& r : kReserved)
              if (w.index >= r.first && w.index <= r.last) {
                error(v, "object " + hex4(w.index) + " is written by the master from " + r.owner +
                             ": set that instead of an sdo entry");
                ok = false;
              }
          } else ok = false;
        } else ok = false;
        if (find(el, "sub_index", v)) {
          if (get_int(v, 0, 255, x)) w.sub_index = static_cast<std::uint8_t>(x);
          else ok = false;
        }
        const SdoType* type = nullptr;
        if (require(el, "type", e.Mark(), ep, v)) {
          std::string t;
          if (get_string(v, t)) {
            for (const SdoType& s : kSdoTypes)
              if (t == s.name || t == s.cia_name) type = &s;
            if (type == nullptr)
              error(v, "must be one of u8, i8, u16, i16, u32, i32 (or UNSIGNED8 ... INTEGER32) (got '" + t + "')");
          }
        }
        if (type == nullptr) ok = false;
        if (require(el, "value", e.Mark(), ep, v) && type != nullptr) {
          const std::int64_t lo = type->is_signed ? -(std::int64_t{1} << (8 * type->size - 1)) : 0;
          const std::int64_t hi = type->is_signed ? (std::int64_t{1} << (8 * type->size - 1)) - 1
                                                  : (std::int64_t{1} << (8 * type->size)) - 1;
          if (get_int(v, lo, hi, x)) {
            w.value = x;
            w.size = type->size;
            w.is_signed = type->is_signed;
          } else ok = false;
        } else ok = false;
        if (ok) n.sdo.push_back(w);
      }
    }
  }

  // RPDO1 / TPDO1 / TPDO2 as the master maps them (hal/canopen/pdo.hpp); any
  // other PDO only as `enabled: false`.
  void read_pdos(const Layers& l, bool rpdo, std::uint8_t node_id, Tpdo1& t1) {
    const char* kind = rpdo ? "rpdo" : "tpdo";
    const char* upper = rpdo ? "RPDO" : "TPDO";
    const Layers pdos = sub(l, kind);
    // The PDO numbers in file order, each once.
    struct Number {
      std::string key;
      int number;
      YAML::Mark mark;
      std::string path;
    };
    std::vector<Number> numbers;
    for (const Layer& x : pdos) {
      for (auto it = x.map.begin(); it != x.map.end(); ++it) {
        std::int64_t num_ = 0;
        const std::string kp = join_path(x.path, it->first.IsScalar() ? it->first.Scalar() : "?");
        if (!plain_scalar(it->first) || !parse_int(it->first.Scalar(), num_) || num_ < 1 || num_ > 512) {
          error(it->first.Mark(), kp, std::string("must be a ") + upper + " number 1..512 (got " + describe(it->first) + ")");
          continue;
        }
        const std::string key = it->first.Scalar();
        if (std::find_if(numbers.begin(), numbers.end(), [&](const Number& p) { return p.key == key; }) == numbers.end())
          numbers.push_back({key, static_cast<int>(num_), it->first.Mark(), kp});
      }
    }
    for (const Number& at : numbers) {
      const std::string& key = at.key;
      const int number = at.number;
      const Layers p = sub(pdos, key);
      for (const Layer& x : p) check_keys(x.map, x.path, keys(kPdoKeys));
      const bool used = rpdo ? number == 1 : number <= 2;
      bool enabled = true;
      Val v;
      const bool stated_enabled = find(p, "enabled", v);
      if (stated_enabled && !get_bool(v, enabled)) continue;
      const std::string name = std::string(upper) + std::to_string(number);
      if (!used) {
        if (enabled) {
          error(stated_enabled ? v.mark : at.mark, stated_enabled ? v.path : at.path,
                name + " is not supported: this master uses " + (rpdo ? "RPDO1" : "TPDO1 and TPDO2") +
                    " only (hal/canopen/pdo.hpp); state it as `enabled: false` or leave it out");
        }
        continue;
      }
      if (!enabled) {
        error(v, name + " must be enabled: the master's cyclic exchange uses it");
        continue;
      }
      if (find(p, "transmission", v)) {
        std::int64_t t = 0;
        if (get_int(v, 0, 255, t) && t != co::kPdoSynchronous)
          error(v, "mapping not supported: this master's PDOs are synchronous, transmission type 1 (every SYNC) (got " +
                       v.node.Scalar() + ")");
      }
      const std::uint32_t base = rpdo ? 0x200u : number == 1 ? 0x180u : 0x280u;
      if (find(p, "cob_id", v)) {
        std::int64_t id = 0;
        const bool is_auto = v.node.IsScalar() && v.node.Scalar() == "auto";
        if (!is_auto && !(plain_scalar(v.node) && parse_int(v.node.Scalar(), id) &&
                          id == static_cast<std::int64_t>(base + node_id)))
          error(v, "must be auto or " + hex4(base + node_id) + ", the CiA 301 default for node " +
                       std::to_string(node_id) + ": this master uses the default COB-IDs (got " + describe(v.node) + ")");
      }
      if (!find(p, "mapping", v)) continue;
      std::vector<std::uint32_t> got;
      std::string got_text;
      bool ok = v.node.IsSequence();
      if (!ok) error(v, "must be a list of {index, sub_index} (got " + describe(v.node) + ")");
      for (std::size_t i = 0; ok && i < v.node.size(); ++i) {
        const YAML::Node e = v.node[i];
        const std::string ep = v.path + "[" + std::to_string(i) + "]";
        if (!e.IsMap()) {
          error(mark_of(e, v.node), ep, "must be a mapping {index, sub_index} (got " + describe(e) + ")");
          ok = false;
          break;
        }
        check_keys(e, ep, keys(kEntryKeys));
        const Layers el{{e, ep}};
        Val iv;
        std::int64_t index = 0, subi = 0;
        if (!require(el, "index", e.Mark(), ep, iv) || !get_int(iv, 0, 0xFFFF, index)) {
          ok = false;
          break;
        }
        if (find(el, "sub_index", iv) && !get_int(iv, 0, 255, subi)) {
          ok = false;
          break;
        }
        got.push_back(static_cast<std::uint32_t>(index) << 8 | static_cast<std::uint32_t>(subi));
        got_text += (got_text.empty() ? "" : ", ") + hex4(static_cast<std::uint32_t>(index)) + ":" + std::to_string(subi);
      }
      if (!ok) continue;
      auto entries = [](const co::PdoMapping& m) {
        std::vector<std::uint32_t> e;
        for (int i = 0; i < m.count; ++i)
          e.push_back(m.entries[static_cast<std::size_t>(i)] >> 8);  // index << 8 | sub
        return e;
      };
      std::string expected;
      bool match = false;
      if (rpdo) {
        match = got == entries(co::kRpdo1);
        expected = "0x6040:0 (controlword), 0x6071:0 (target torque)";
      } else if (number == 1) {
        const bool lean = got == entries(co::kTpdo1Lean), full = got == entries(co::kTpdo1Full);
        match = lean || full;
        expected = "0x6041:0 (statusword), 0x6064:0 (position actual) and optionally 0x6077:0 (torque actual)";
        if (match) t1 = {true, lean, v};
      } else {
        match = got == entries(co::kTpdo2);
        expected = "0x606C:0 (velocity actual)";
      }
      if (!match)
        error(v, "mapping not supported: this master maps " + name + " as " + expected + " (got " +
                     (got_text.empty() ? std::string("nothing") : got_text) +
                     "); its PDO layout is fixed (hal/canopen/pdo.hpp)");
    }
  }

  struct Error {
    int line, column;
    std::string text;
  };
  std::string source_;
  fs::path base_dir_;
  std::vector<Error> errors_;
  BusFile file_;
  bool period_ok_ = false, buses_ok_ = false;
  std::vector<Val> bus_marks_;
  std::vector<Val> node_id_marks_;  // found: the node's id is valid
  std::vector<bool> bus_ok_;        // the node's bus is valid
  int count_ = 0;
  std::vector<Tpdo1> tpdo1_;
};

std::string c_string(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto u = static_cast<unsigned char>(ch);
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (u < 0x20 || u >= 0x7F) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\%03o", u);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

std::string double_literal(double v) {
  std::string s = num(v);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // 100 -> 100.0
  return s;
}

const char* quick_stop_name(hal::cia402::QuickStopOption o) {
  static const char* const names[] = {"disable_drive",       "slow_down_ramp",       "quick_stop_ramp",
                                      "current_limit",       "voltage_limit",        "slow_down_ramp_stay",
                                      "quick_stop_ramp_stay", "current_limit_stay", "voltage_limit_stay"};
  const int i = static_cast<int>(o);
  return i >= 0 && i <= 8 ? names[i] : "quick_stop_ramp";
}

const char* abort_connection_name(hal::cia402::AbortConnectionOption o) {
  static const char* const names[] = {"no_action", "fault", "disable_voltage", "quick_stop"};
  const int i = static_cast<int>(o);
  return i >= 0 && i <= 3 ? names[i] : "quick_stop";
}

bool identifier(const std::string& s) {
  if (s.empty() || std::isdigit(static_cast<unsigned char>(s[0]))) return false;
  return std::all_of(s.begin(), s.end(), [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; });
}

}  // namespace

int BusFile::bus_index(const std::string& name) const {
  const auto at = std::find(master.buses.begin(), master.buses.end(), name);
  return at == master.buses.end() ? -1 : static_cast<int>(at - master.buses.begin());
}

Expected<BusFile> read_bus_text(const std::string& text, const std::string& source, const std::string& base_dir) {
  try {
    Reader r(source, base_dir.empty() ? fs::path(".") : fs::path(base_dir));
    Expected<BusFile> out = r.read(text);
    if (out.ok()) out.value.source = source;
    return out;
  } catch (...) {  // only allocation failure can get here
    Expected<BusFile> out;
    out.error = source + ": out of memory while reading";
    return out;
  }
}

Expected<BusFile> read_bus_file(const std::string& path) {
  Expected<BusFile> out;
  try {
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
      out.error = path + ": cannot read the bus file (a directory)";
      return out;
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) {
      out.error = path + ": cannot read the bus file (" + std::strerror(errno) + ")";
      return out;
    }
    std::ostringstream ss;
    ss << in.rdbuf();
    if (in.bad()) {
      out.error = path + ": cannot read the bus file";
      return out;
    }
    fs::path dir = fs::path(path).parent_path();
    return read_bus_text(ss.str(), path, dir.empty() ? "." : dir.string());
  } catch (const std::exception& e) {
    out.error = path + ": cannot read the bus file (" + e.what() + ")";
    return out;
  }
}

Expected<hal::canopen::MasterConfig> to_master_config(const BusFile& f) {
  Expected<co::MasterConfig> out;
  co::MasterConfig& c = out.value;
  const int n = static_cast<int>(f.nodes.size());
  const int buses = static_cast<int>(f.master.buses.size());
  if (n < 1 || n > co::kMaxDrives) {
    out.error = f.source + ": " + std::to_string(n) + " drives: the master carries 1.." + std::to_string(co::kMaxDrives);
    return out;
  }
  if (buses < 1 || buses > co::kMaxBuses) {
    out.error = f.source + ": " + std::to_string(buses) + " buses: the master carries 1.." + std::to_string(co::kMaxBuses);
    return out;
  }
  c.drives = n;
  for (int i = 0; i < n; ++i) c.channel[static_cast<std::size_t>(i)] = f.nodes[static_cast<std::size_t>(i)].channel;
  c.buses = buses;
  c.period = static_cast<hal::TimeNs>(std::llround(f.master.sync_period * 1e9));
  c.bitrate = f.master.bitrate;
  c.lean_tpdo1 = f.lean_tpdo1;
  c.master_node = f.master.node_id;
  c.master_heartbeat_ms = f.master.heartbeat_producer_ms;
  c.drive_heartbeat_ms = f.master.drive_heartbeat_producer_ms;
  c.drive_consumer_ms = f.master.drive_heartbeat_consumer_ms;
  c.rpdo_timeout_ms = f.master.rpdo_timeout_ms;
  c.heartbeat_timeout = static_cast<hal::TimeNs>(f.master.heartbeat_timeout_ms) * hal::kNsPerMs;
  c.sdo_timeout = static_cast<hal::TimeNs>(f.master.sdo_timeout_ms) * hal::kNsPerMs;
  c.boot_timeout = static_cast<hal::TimeNs>(f.master.boot_timeout_ms) * hal::kNsPerMs;
  c.quick_stop_option = static_cast<hal::cia402::QuickStopOption>(f.master.quick_stop_option);
  c.abort_connection = static_cast<hal::cia402::AbortConnectionOption>(f.master.abort_connection_option);
  int bad = -1;
  const co::JointMapError e = co::validate_map(c.channel.data(), n, buses, bad);
  if (e != co::JointMapError::ok)
    out.error = f.source + ": joint '" + f.nodes[static_cast<std::size_t>(bad)].name + "': " + co::to_string(e);
  return out;
}

Expected<RobotJointMap> to_robot_joint_map(const BusFile& f) {
  Expected<RobotJointMap> out;
  const int n = static_cast<int>(f.nodes.size());
  if (n < 1 || n > kMaxRobotJoints) {
    out.error = f.source + ": " + std::to_string(n) + " joints: a joint map carries 1.." + std::to_string(kMaxRobotJoints);
    return out;
  }
  out.value.joints = n;
  for (int i = 0; i < n; ++i) out.value.channel[static_cast<std::size_t>(i)] = f.nodes[static_cast<std::size_t>(i)].channel;
  int bad = -1;
  const co::JointMapError e =
      co::validate_map(out.value.channel.data(), n, static_cast<int>(f.master.buses.size()), bad);
  if (e != co::JointMapError::ok)
    out.error = f.source + ": joint '" + f.nodes[static_cast<std::size_t>(bad)].name + "': " + co::to_string(e);
  return out;
}

std::string bus_header(const BusFile& f, const std::string& name) {
  std::ostringstream h;
  const std::string from = fs::path(f.source).filename().string();
  h << "// Generated from " << (from.empty() ? std::string("a bus file") : from)
    << " by osftde::sim::bus_header(); do not edit.\n";
  if (!identifier(name)) {
    h << "#error " << c_string("bus_header: '" + name + "' is not a C++ identifier") << "\n";
    return h.str();
  }
  const Expected<co::MasterConfig> mc = to_master_config(f);
  if (!mc.ok()) {
    h << "#error " << c_string("bus_header: " + mc.error) << "\n";
    return h.str();
  }
  const co::MasterConfig& c = mc.value;
  const std::size_t n = f.nodes.size();
  h << "// The drive-side limits (limits:, option_codes:) and the extra SDO writes (sdo:) of the\n"
       "// bus file are not here: the master has no configuration for them yet.\n"
       "#pragma once\n\n"
       "#include <array>\n"
       "#include <cstdint>\n\n"
       "#include \"osftde/hal/canopen/master.hpp\"\n\n"
       "namespace osftde::generated::" << name << " {\n\n"
       "inline constexpr int kDrives = " << n << ";\n"
       "inline constexpr int kBuses = " << f.master.buses.size() << ";\n"
       "inline constexpr const char* kBusNames[kBuses] = {";
  for (std::size_t b = 0; b < f.master.buses.size(); ++b) h << (b ? ", " : "") << c_string(f.master.buses[b]);
  h << "};\n"
       "inline constexpr const char* kJointNames[kDrives] = {";
  for (std::size_t i = 0; i < n; ++i) h << (i ? ", " : "") << c_string(f.nodes[i].name);
  h << "};\n\n"
       "// bus, node, sign, gear_ratio, counts_per_turn, rated_torque [N m], max_torque_per_mille\n"
       "constexpr hal::canopen::JointChannel channel(std::uint8_t bus, std::uint8_t node, std::int8_t sign, double gear_ratio,\n"
       "                                             std::uint32_t counts_per_turn, double rated_torque,\n"
       "                                             std::uint16_t max_torque_per_mille) {\n"
       "  hal::canopen::JointChannel c{};\n"
       "  c.bus = bus;\n"
       "  c.node = node;\n"
       "  c.sign = sign;\n"
       "  c.gear_ratio = gear_ratio;\n"
       "  c.counts_per_turn = counts_per_turn;\n"
       "  c.rated_torque = rated_torque;\n"
       "  c.max_torque_per_mille = max_torque_per_mille;\n"
       "  return c;\n"
       "}\n\n"
       "inline constexpr std::array<hal::canopen::JointChannel, kDrives> kChannels = {{\n";
  for (std::size_t i = 0; i < n; ++i) {
    const co::JointChannel& j = f.nodes[i].channel;
    h << "    channel(" << int{j.bus} << ", " << int{j.node} << ", " << int{j.sign} << ", " << double_literal(j.gear_ratio)
      << ", " << j.counts_per_turn << "u, " << double_literal(j.rated_torque) << ", " << j.max_torque_per_mille
      << "),  // " << f.nodes[i].name << "\n";
  }
  h << "}};\n\n"
       "constexpr hal::canopen::MasterConfig master_config() {\n"
       "  hal::canopen::MasterConfig c{};\n"
       "  c.drives = kDrives;\n"
       "  for (int i = 0; i < kDrives; ++i) c.channel[static_cast<std::size_t>(i)] = kChannels[static_cast<std::size_t>(i)];\n"
       "  c.buses = kBuses;\n"
       "  c.period = " << c.period << ";  // ns\n"
       "  c.bitrate = " << double_literal(c.bitrate) << ";\n"
       "  c.lean_tpdo1 = " << (c.lean_tpdo1 ? "true" : "false") << ";\n"
       "  c.master_node = " << int{c.master_node} << ";\n"
       "  c.master_heartbeat_ms = " << c.master_heartbeat_ms << ";\n"
       "  c.drive_heartbeat_ms = " << c.drive_heartbeat_ms << ";\n"
       "  c.drive_consumer_ms = " << c.drive_consumer_ms << ";\n"
       "  c.rpdo_timeout_ms = " << c.rpdo_timeout_ms << ";\n"
       "  c.heartbeat_timeout = " << c.heartbeat_timeout << ";  // ns\n"
       "  c.sdo_timeout = " << c.sdo_timeout << ";  // ns\n"
       "  c.boot_timeout = " << c.boot_timeout << ";  // ns\n"
       "  c.quick_stop_option = hal::cia402::QuickStopOption::" << quick_stop_name(c.quick_stop_option) << ";  // "
    << static_cast<int>(c.quick_stop_option) << "\n"
       "  c.abort_connection = hal::cia402::AbortConnectionOption::" << abort_connection_name(c.abort_connection)
    << ";  // " << static_cast<int>(c.abort_connection) << "\n"
       "  return c;\n"
       "}\n"
       "inline constexpr hal::canopen::MasterConfig kMasterConfig = master_config();\n\n"
       "}  // namespace osftde::generated::" << name << "\n";
  return h.str();
}

}  // namespace osftde::sim
