// Scenario parsing and validation (docs/scenario-format.md, interface.md "Scenario file").
//
// Every check throws ScenarioError(path, message) with the JSON path of the offending
// value and a message of the form "expected ..., got ...[; fix]". The checks here are the
// ones that need nothing but the file; pole counts, Jordan structure, graph assumptions
// and z(0) lengths depend on the design and are checked there.

#include "formpursuit/model/scenario.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <initializer_list>
#include <map>
#include <set>
#include <sstream>
#include <system_error>
#include <tuple>
#include <utility>

#include "formpursuit/core/errors.hpp"
#include "formpursuit/core/format.hpp"
#include "formpursuit/model/ranges.hpp"
#include "formpursuit/model/switching_types.hpp"

namespace formpursuit {
namespace {

using json = nlohmann::json;
using Complex = std::complex<double>;
using Keys = std::initializer_list<std::string_view>;

// Orders beyond this make no physical sense for a pursued target and would only
// inflate the exosystem; the limit also keeps 3(order + 1) far from int overflow.
constexpr int kMaxTargetOrder = 20;

// ---------------------------------------------------------------- message text

/// A number as a user would write it in the file (integers without ".0").
std::string fmt(double x) { return format_shortest(x); }

std::string fmt(Complex p) {
  if (p.imag() == 0) return fmt(p.real());
  return fmt(p.real()) + (p.imag() < 0 ? "-" : "+") + fmt(std::abs(p.imag())) + "j";
}

std::string entries(std::size_t n) { return std::to_string(n) + (n == 1 ? " entry" : " entries"); }

/// A short description of a JSON value for the "got ..." part of a message.
std::string describe(const json& j) {
  switch (j.type()) {
    case json::value_t::null: return "null";
    case json::value_t::boolean: return j.get<bool>() ? "true" : "false";
    case json::value_t::string: {
      std::string s = j.get<std::string>();
      if (s.size() > 32) {
        // Cut before a UTF-8 continuation byte (10xxxxxx), never inside a character.
        std::size_t cut = 29;
        while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
        s = s.substr(0, cut) + "...";
      }
      return "the string " + json(s).dump(-1, ' ', false, json::error_handler_t::replace);
    }
    case json::value_t::array: return j.empty() ? "an empty array" : "an array of " + entries(j.size());
    case json::value_t::object: return "an object";
    default: return j.is_number() ? fmt(j.get<double>()) : std::string(j.type_name());
  }
}

std::string join(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

// ---------------------------------------------------------------- JSON access layer

/// A JSON value together with its path, so that every error can name its place.
struct Field {
  const json& value;
  std::string path;

  [[noreturn]] void fail(const std::string& message) const { throw ScenarioError(path, message); }
  Field at(std::size_t i) const { return {value[i], path + "[" + std::to_string(i) + "]"}; }
};

/// A JSON object whose keys have been checked against the allowed set.
struct Object {
  Field self;

  std::optional<Field> get(std::string_view key) const {
    const auto it = self.value.find(std::string(key));
    if (it == self.value.end()) return std::nullopt;
    return Field{*it, join(self.path, key)};
  }
  Field required(std::string_view key, std::string_view expected) const {
    if (auto field = get(key)) return *field;
    throw ScenarioError(join(self.path, key), "required field missing (expected " + std::string(expected) + ")");
  }
};

// A typo such as "formatoin" must not silently drop the field, so unknown keys are errors.
Object read_object(const Field& f, Keys allowed) {
  if (!f.value.is_object()) f.fail("expected an object, got " + describe(f.value));
  for (const auto& item : f.value.items()) {
    const std::string& key = item.key();
    if (std::find(allowed.begin(), allowed.end(), key) != allowed.end()) continue;
    std::string list, suggestion;
    for (std::string_view name : allowed) {
      list += (list.empty() ? "" : ", ") + std::string(name);
      if (suggestion.empty() && edit_distance(key, name) <= 2) suggestion = name;
    }
    std::string message = "unknown key; allowed keys here: " + list;
    if (!suggestion.empty()) message += " (did you mean \"" + suggestion + "\"?)";
    throw ScenarioError(join(f.path, key), message);
  }
  return Object{f};
}

// nlohmann refuses literals beyond the double range at parse time; this check keeps the
// guarantee for values that reach us any other way.
double read_number(const Field& f) {
  if (!f.value.is_number()) f.fail("expected a number, got " + describe(f.value));
  const double x = f.value.get<double>();
  if (!std::isfinite(x)) f.fail("expected a finite number, got " + fmt(x));
  return x;
}

/// A number in its range of the one table (model/ranges.hpp) that the command line reads too.
double read_in_range(const Field& f, const RealRange& range) {
  const double x = read_number(f);
  if (const auto why = range_violation(range, x)) f.fail(*why);
  return x;
}

/// An actuator limit (ranges::u_max): a number > 0, or the string "inf" (JSON has no
/// infinity; the command line's spelling) for none.
double read_u_max(const Field& f) {
  if (f.value.is_string() && f.value.get<std::string>() == "inf") return ranges::kInfinity;
  return read_in_range(f, ranges::u_max);
}

/// An integer in [min, INT_MAX]; 3.0 counts as an integer since JSON has one number type.
int read_int(const Field& f, int min, std::string_view expected) {
  const json& j = f.value;
  const std::string message = "expected " + std::string(expected) + ", got " + describe(j);
  if (!j.is_number()) f.fail(message);
  const double x = j.get<double>();
  if (!std::isfinite(x) || x != std::floor(x) || x < min) f.fail(message);
  if (x > INT_MAX) f.fail("expected " + std::string(expected) + " of at most " + std::to_string(INT_MAX) + ", got " + describe(j));
  return static_cast<int>(x);
}

bool read_bool(const Field& f) {
  if (!f.value.is_boolean()) f.fail("expected true or false, got " + describe(f.value));
  return f.value.get<bool>();
}

Eigen::VectorXd read_vector(const Field& f) {
  if (!f.value.is_array()) f.fail("expected an array of numbers, got " + describe(f.value));
  Eigen::VectorXd v(static_cast<Eigen::Index>(f.value.size()));
  for (std::size_t i = 0; i < f.value.size(); ++i) v(static_cast<Eigen::Index>(i)) = read_number(f.at(i));
  return v;
}

/// A vector of exactly n entries; `why` explains n to the user.
Eigen::VectorXd read_vector(const Field& f, Eigen::Index n, const std::string& why) {
  const std::string expected = "expected an array of " + entries(static_cast<std::size_t>(n)) + why;
  if (!f.value.is_array()) f.fail(expected + ", got " + describe(f.value));
  if (f.value.size() != static_cast<std::size_t>(n)) f.fail(expected + ", got " + entries(f.value.size()));
  return read_vector(f);
}

/// An array of equally long rows of numbers ([] is 0 x 0).
Eigen::MatrixXd read_matrix(const Field& f) {
  if (!f.value.is_array()) f.fail("expected a matrix (an array of rows), got " + describe(f.value));
  const std::size_t rows = f.value.size();
  const std::size_t cols = rows > 0 && f.value[0].is_array() ? f.value[0].size() : 0;
  Eigen::MatrixXd m(static_cast<Eigen::Index>(rows), static_cast<Eigen::Index>(cols));
  for (std::size_t r = 0; r < rows; ++r) {
    const Field row = f.at(r);
    if (!row.value.is_array()) row.fail("expected a matrix row (an array of numbers), got " + describe(row.value));
    if (row.value.size() != cols) row.fail("expected " + entries(cols) + " like row 0, got " + entries(row.value.size()));
    for (std::size_t c = 0; c < cols; ++c)
      m(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) = read_number(row.at(c));
  }
  return m;
}

void require_shape(const Field& f, const Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols,
                   const std::string& why) {
  if (m.rows() == rows && m.cols() == cols) return;
  f.fail("expected a " + std::to_string(rows) + " x " + std::to_string(cols) + " matrix " + why + ", got " +
         std::to_string(m.rows()) + " x " + std::to_string(m.cols()));
}

// ---------------------------------------------------------------- parsing the text

/// Follows the parser's position as a JSON path. It rejects duplicate keys (JSON parsers
/// silently keep the last value, which would hide an edit) and locates number overflows,
/// which the parser reports without a position.
class ParsePathTracker {
 public:
  void start(bool is_object) { frames_.push_back({is_object, {}, {}, 0}); }
  void end() {
    frames_.pop_back();
    next_element();
  }
  void value() { next_element(); }
  void key(const std::string& key) { on_key(key); }

  std::string path() const {
    std::string out;
    for (const Frame& frame : frames_) {
      if (!frame.is_object) out += "[" + std::to_string(frame.index) + "]";
      else if (!frame.key.empty()) out = join(out, frame.key);
    }
    return out;
  }

 private:
  struct Frame {
    bool is_object;
    std::set<std::string> keys;
    std::string key;
    std::size_t index;
  };

  void next_element() {
    if (!frames_.empty() && !frames_.back().is_object) ++frames_.back().index;
  }
  void on_key(const std::string& key) {
    Frame& top = frames_.back();
    top.key = key;
    if (!top.keys.insert(key).second)
      throw ScenarioError(path(), "duplicate key; JSON keeps only the last value, so remove one of them");
  }

  std::vector<Frame> frames_;
};

/// nlohmann's DOM builder with the tracker beside it, as a SAX handler. (json::parse with a
/// callback builds the DOM by json_sax_dom_callback_parser, whose end_object scans the parent
/// for discarded values: quadratic in the length of an array of objects, hours for the
/// 1 000 000 drones of `generate --drones 1000000`; docs/performance.md section 15. The plain
/// DOM parser builds the same value in linear time.) Same events in the same order as the
/// callback saw them, so the same duplicate-key errors and overflow paths.
class TrackingDomSax {
 public:
  using number_integer_t = json::number_integer_t;
  using number_unsigned_t = json::number_unsigned_t;
  using number_float_t = json::number_float_t;
  using string_t = json::string_t;
  using binary_t = json::binary_t;

  TrackingDomSax(json& result, ParsePathTracker& tracker) : dom_(result, /*allow_exceptions=*/true), tracker_(tracker) {}

  bool null() { return value(dom_.null()); }
  bool boolean(bool v) { return value(dom_.boolean(v)); }
  bool number_integer(number_integer_t v) { return value(dom_.number_integer(v)); }
  bool number_unsigned(number_unsigned_t v) { return value(dom_.number_unsigned(v)); }
  bool number_float(number_float_t v, const string_t& s) { return value(dom_.number_float(v, s)); }
  bool string(string_t& v) { return value(dom_.string(v)); }
  bool binary(binary_t& v) { return value(dom_.binary(v)); }
  bool start_object(std::size_t n) {
    tracker_.start(true);
    return dom_.start_object(n);
  }
  bool key(string_t& k) {
    tracker_.key(k);
    return dom_.key(k);
  }
  bool end_object() {
    tracker_.end();
    return dom_.end_object();
  }
  bool start_array(std::size_t n) {
    tracker_.start(false);
    return dom_.start_array(n);
  }
  bool end_array() {
    tracker_.end();
    return dom_.end_array();
  }
  template <class Exception>
  bool parse_error(std::size_t position, const std::string& last_token, const Exception& ex) {
    return dom_.parse_error(position, last_token, ex);  // throws ex (allow_exceptions)
  }

 private:
  bool value(bool ok) {
    tracker_.value();
    return ok;
  }
  nlohmann::detail::json_sax_dom_parser<json> dom_;
  ParsePathTracker& tracker_;
};

/// The parser's message without its "[json.exception.parse_error.101] " prefix.
std::string parser_message(const json::exception& e) {
  const std::string what = e.what();
  const auto end = what.find("] ");
  return end == std::string::npos ? what : what.substr(end + 2);
}

json parse_json(std::string_view text, const std::string& source) {
  if (text.find_first_not_of(" \t\r\n") == std::string_view::npos)
    throw ScenarioError("", source + ": the file is empty; expected a JSON object describing the scenario");
  ParsePathTracker tracker;
  try {
    json result;
    TrackingDomSax sax(result, tracker);
    json::sax_parse(text.begin(), text.end(), &sax, nlohmann::detail::input_format_t::json, /*strict=*/true,
                    /*ignore_comments=*/true);
    return result;
  } catch (const json::parse_error& e) {
    throw ScenarioError("", source + ": not valid JSON (byte " + std::to_string(e.byte) + "): " + parser_message(e));
  } catch (const json::out_of_range& e) {
    // "number overflow parsing '1e999'": a literal beyond the double range (it would be inf).
    const std::string where = tracker.path();
    throw ScenarioError(where.empty() ? source : where,
                        "expected a finite number, got a literal beyond the double range (" + parser_message(e) + ")");
  } catch (const json::exception& e) {
    throw ScenarioError("", source + ": not valid JSON: " + parser_message(e));
  }
}

// ---------------------------------------------------------------- scenario sections

Target read_target(const Field& f) {
  const Object o = read_object(f, {"order", "state0"});
  Target t;
  const Field order = o.required("order", "the polynomial order n of r0(t), an integer >= 0");
  t.order = read_int(order, 0, "an integer order >= 0");
  if (t.order > kMaxTargetOrder)
    order.fail("expected an order <= " + std::to_string(kMaxTargetOrder) + ", got " + std::to_string(t.order));
  const int n = t.order;
  t.state0 = read_vector(o.required("state0", "col(r0, r0', ..., r0^(n)) at t = 0"), 3 * (n + 1),
                         " (3(order + 1) with order " + std::to_string(n) +
                             ": r0 and its derivatives up to order " + std::to_string(n) + ", x y z each)");
  return t;
}

Formation read_formation(const Field& f) {
  const Object o = read_object(f, {"Phi", "phi", "h0"});
  Formation formation;
  const Field h0 = o.required("h0", "the generator's initial state, an array of numbers");
  formation.h0 = read_vector(h0);
  if (formation.h0.size() == 0)
    h0.fail("expected at least 1 entry, got an empty array; omit \"formation\" for a drone without formation");
  // h0 fixes the generator order n_i; the matrices must agree with it.
  const Eigen::Index n = formation.h0.size();
  const std::string why = "(h0 has " + entries(static_cast<std::size_t>(n)) + ")";
  const Field Phi = o.required("Phi", "the n x n generator matrix");
  formation.Phi = read_matrix(Phi);
  require_shape(Phi, formation.Phi, n, n, why);
  const Field phi = o.required("phi", "the 3 x n output matrix");
  formation.phi = read_matrix(phi);
  require_shape(phi, formation.phi, 3, n, "(one row per axis; h0 has " + entries(static_cast<std::size_t>(n)) + ")");
  return formation;
}

Complex read_pole(const Field& f) {
  Complex p;
  if (f.value.is_number()) {
    p = read_number(f);
  } else if (f.value.is_object()) {
    const Object o = read_object(f, {"re", "im"});
    const auto im = o.get("im");
    p = Complex(read_number(o.required("re", "the real part")), im ? read_number(*im) : 0.0);
  } else {
    f.fail("expected a pole: a number or {\"re\": x, \"im\": y}, got " + describe(f.value));
  }
  if (!(p.real() < 0))
    f.fail("pole " + fmt(p) + " has real part >= 0; the closed loop must be Hurwitz, so every pole needs a negative "
           "real part");
  // Gains grow like |pole|^n (Ackermann) and must cancel the plant to rounding: beyond 1e6 rad/s
  // a design is meaningless in double precision (and |pole|^n overflows long before 1e300).
  constexpr double kMaxPoleMagnitude = 1e6;
  if (!(std::abs(p) <= kMaxPoleMagnitude))
    f.fail("pole " + fmt(p) + " has magnitude " + format_significant(std::abs(p)) + " above " +
           "1e6 rad/s; the gains grow like |pole|^n and the design would be meaningless in "
           "double precision");
  return p;
}

/// Complex poles must come in conjugate pairs (with multiplicity) for real gains to exist.
void check_conjugates(const Field& f, const std::vector<Complex>& poles) {
  std::vector<bool> matched(poles.size(), false);
  for (std::size_t i = 0; i < poles.size(); ++i) {
    if (poles[i].imag() == 0 || matched[i]) continue;
    const Complex conjugate = std::conj(poles[i]);
    std::size_t j = i + 1;
    while (j < poles.size() && (matched[j] || poles[j] != conjugate)) ++j;
    if (j == poles.size())
      f.at(i).fail("complex pole " + fmt(poles[i]) + " has no conjugate in this list; add {\"re\": " +
                   fmt(conjugate.real()) + ", \"im\": " + fmt(conjugate.imag()) + "}");
    matched[i] = matched[j] = true;
  }
}

std::vector<Complex> read_pole_list(const Field& f) {
  if (!f.value.is_array()) f.fail("expected an array of poles, got " + describe(f.value));
  std::vector<Complex> poles;
  for (std::size_t i = 0; i < f.value.size(); ++i) poles.push_back(read_pole(f.at(i)));
  check_conjugates(f, poles);
  return poles;
}

// Pole counts are not checked here: they depend on the minimal polynomial (design stage).
PoleSpec read_poles(const Field& f) {
  PoleSpec spec;
  if (f.value.is_object()) {
    const Object o = read_object(f, {"x", "y", "z"});
    spec.per_axis = true;
    spec.axes[0] = read_pole_list(o.required("x", "the x axis's poles"));
    spec.axes[1] = read_pole_list(o.required("y", "the y axis's poles"));
    spec.axes[2] = read_pole_list(o.required("z", "the z axis's poles"));
  } else if (f.value.is_array()) {
    spec.flat = read_pole_list(f);
  } else {
    f.fail("expected an array of poles or an object {\"x\": [...], \"y\": [...], \"z\": [...]}, got " +
           describe(f.value));
  }
  return spec;
}

DesignSpec read_design(const Field& f) {
  const Object o = read_object(f, {"controller_poles", "observer_poles"});
  DesignSpec design;
  design.controller_poles = read_poles(o.required("controller_poles", "the 3(2 + m) poles of K_i"));
  design.observer_poles = read_poles(o.required("observer_poles", "the 6 poles of L_i"));
  return design;
}

/// A drone's own design block: each pole list may be omitted, the top-level block's then applies.
struct DroneDesignBlock {
  int id{0};
  std::optional<PoleSpec> controller_poles, observer_poles;
};

DroneDesignBlock read_drone_design(const Field& f, int id) {
  const Object o = read_object(f, {"controller_poles", "observer_poles"});
  DroneDesignBlock block{id, std::nullopt, std::nullopt};
  if (const auto c = o.get("controller_poles")) block.controller_poles = read_poles(*c);
  if (const auto l = o.get("observer_poles")) block.observer_poles = read_poles(*l);
  if (!block.controller_poles && !block.observer_poles)
    f.fail("expected \"controller_poles\" and/or \"observer_poles\" (a list left out is the top-level design's), "
           "got an empty object");
  return block;
}

/// The drone's design: its own lists, the top-level block's where it gives none.
DesignSpec complete_design(const DroneDesignBlock& block, const DesignSpec& global) {
  return DesignSpec{block.controller_poles.value_or(global.controller_poles),
                    block.observer_poles.value_or(global.observer_poles)};
}

Drone read_drone(const Field& f, int file_index, std::vector<DroneDesignBlock>& designs) {
  const Keys keys = {"id", "k_nominal", "w", "sees_target", "p0", "v0", "formation", "design", "u_max", "tau"};
  if (!f.value.is_object()) f.fail("expected a drone object, got " + describe(f.value));
  // The id goes into every later path ("drones[2] (id 3).formation.Phi"), so it is read
  // first; without one, an unknown key (perhaps a misspelt "id") is the better report.
  if (!f.value.contains("id")) (void)read_object(f, keys);
  Drone d;
  d.file_index = file_index;
  d.id = read_int(Object{f}.required("id", "a positive integer"), 1, "a positive integer id");
  const Object o = read_object(Field{f.value, d.json_path()}, keys);
  d.k_nominal = read_in_range(o.required("k_nominal", "the nominal damping k_i* > 0"), ranges::k_nominal);
  if (const auto w = o.get("w")) d.w = read_in_range(*w, ranges::w);
  d.sees_target = read_bool(o.required("sees_target", "true or false"));
  d.p0 = read_vector(o.required("p0", "the initial position [x, y, z]"), 3, " (x, y, z)");
  if (const auto v0 = o.get("v0")) d.v0 = read_vector(*v0, 3, " (x, y, z)");
  if (const auto formation = o.get("formation")) {
    d.formation = read_formation(*formation);
  } else {
    d.formation.phi = Eigen::MatrixXd(3, 0);  // r_f = 0: a rigid pursuit
  }
  if (const auto design = o.get("design")) designs.push_back(read_drone_design(*design, d.id));
  if (const auto u_max = o.get("u_max")) d.u_max = read_u_max(*u_max);
  if (const auto tau = o.get("tau")) d.tau = read_in_range(*tau, ranges::tau);
  return d;
}

/// The drones sorted by id; `designs` receives their own design blocks (completed once the
/// top-level block is read).
std::vector<Drone> read_drones(const Field& f, std::vector<DroneDesignBlock>& designs) {
  if (!f.value.is_array()) f.fail("expected an array of drones, got " + describe(f.value));
  if (f.value.empty()) f.fail("expected at least one drone, got an empty array");
  std::vector<Drone> drones;
  std::map<int, int> file_index_of_id;
  for (std::size_t k = 0; k < f.value.size(); ++k) {
    Drone d = read_drone(f.at(k), static_cast<int>(k), designs);
    const auto [it, fresh] = file_index_of_id.emplace(d.id, d.file_index);
    if (!fresh)
      throw ScenarioError(d.json_path() + ".id", "duplicate id " + std::to_string(d.id) + ", also used by drones[" +
                                                     std::to_string(it->second) + "]; ids must be unique");
    drones.push_back(std::move(d));
  }
  if (std::none_of(drones.begin(), drones.end(), [](const Drone& d) { return d.sees_target; }))
    f.fail("no drone sees the target; set \"sees_target\": true on at least one drone");
  std::sort(drones.begin(), drones.end(), [](const Drone& a, const Drone& b) { return a.id < b.id; });
  return drones;
}

std::string id_list(const std::vector<Drone>& drones) {
  std::string out;
  const std::size_t shown = std::min<std::size_t>(drones.size(), 12);
  for (std::size_t i = 0; i < shown; ++i) out += (i ? ", " : "") + std::to_string(drones[i].id);
  return drones.size() > shown ? out + ", ..." : out;
}

int read_endpoint(const Field& f, const Scenario& s) {
  const int id = read_int(f, 1, "a positive integer drone id");
  if (s.index_of(id) < 0) f.fail("no drone has id " + std::to_string(id) + " (ids: " + id_list(s.drones) + ")");
  return id;
}

std::vector<Edge> read_edges(const Field& f, const Scenario& s) {
  if (!f.value.is_array()) f.fail("expected an array of edges {\"from\": j, \"to\": i, \"weight\": a}, got " + describe(f.value));
  std::vector<Edge> edges;
  std::map<std::pair<int, int>, std::size_t> seen;
  for (std::size_t k = 0; k < f.value.size(); ++k) {
    const Field e = f.at(k);
    const Object o = read_object(e, {"from", "to", "weight"});
    Edge edge;
    edge.from = read_endpoint(o.required("from", "the id of the sending drone"), s);
    edge.to = read_endpoint(o.required("to", "the id of the receiving drone"), s);
    if (const auto w = o.get("weight")) edge.weight = read_in_range(*w, ranges::weight);
    if (edge.from == edge.to)
      e.fail("self-loop: drone " + std::to_string(edge.from) + " cannot receive from itself; remove this edge");
    const auto [it, fresh] = seen.emplace(std::pair{edge.from, edge.to}, k);
    if (!fresh)
      e.fail("duplicate of edges[" + std::to_string(it->second) + "] (from " + std::to_string(edge.from) + " to " +
             std::to_string(edge.to) + "); merge them into one edge with the summed weight");
    edges.push_back(edge);
  }
  return edges;
}

Gains read_gains(const Field& f) {
  const Object o = read_object(f, {"mu_eta", "mu_theta"});
  Gains g;
  g.mu_eta = read_in_range(o.required("mu_eta", "the position-estimator gain > 0"), ranges::mu_eta);
  g.mu_theta = read_in_range(o.required("mu_theta", "the target-estimator gain > 0"), ranges::mu_theta);
  return g;
}

/// initial.eta / theta / z: a number filling every entry, or one vector per drone in the
/// file's drone order; `length` < 0 leaves the length to the design stage (z).
InitialValues read_initial_values(const Field& f, const std::vector<Drone>& drones, Eigen::Index length,
                                  const std::string& why) {
  InitialValues values;
  if (f.value.is_number()) {
    values.fill = read_number(f);
    return values;
  }
  if (!f.value.is_array())
    f.fail("expected a number (filling every entry) or an array with one entry per drone, got " + describe(f.value));
  if (f.value.size() != drones.size())
    f.fail("expected one entry per drone (" + std::to_string(drones.size()) +
           ", in the order of the \"drones\" array), got " + entries(f.value.size()) +
           "; or give a number to fill every entry");
  values.per_drone.resize(drones.size());
  values.entry_paths.resize(drones.size());
  for (std::size_t i = 0; i < drones.size(); ++i) {  // i: sorted index, entries are in file order
    const std::size_t k = static_cast<std::size_t>(drones[i].file_index);
    const Field entry{f.value[k], f.path + "[" + std::to_string(k) + "] (id " + std::to_string(drones[i].id) + ")"};
    values.per_drone[i] = length < 0 ? read_vector(entry) : read_vector(entry, length, why);
    values.entry_paths[i] = entry.path;
  }
  return values;
}

void read_initial(const Field& f, Scenario& s) {
  const Object o = read_object(f, {"eta", "theta", "z"});
  if (const auto eta = o.get("eta")) s.eta = read_initial_values(*eta, s.drones, 3, " (x, y, z)");
  if (const auto theta = o.get("theta"))
    s.theta = read_initial_values(*theta, s.drones, s.target_dim(),
                                  " (3(order + 1) with order " + std::to_string(s.target.order) + ")");
  if (const auto z = o.get("z")) s.z = read_initial_values(*z, s.drones, -1, "");
}

SimulationSettings read_simulation(const Field& f) {
  const Object o = read_object(f, {"t_end", "dt", "rtol", "atol", "sample_period"});
  SimulationSettings s;
  const auto set = [&](std::string_view key, double& out, const RealRange& range) {
    if (const auto v = o.get(key)) out = read_in_range(*v, range);
  };
  set("t_end", s.t_end, ranges::t_end);
  set("dt", s.dt, ranges::dt);
  set("rtol", s.rtol, ranges::rtol);
  set("atol", s.atol, ranges::atol);
  if (const auto v = o.get("sample_period")) s.sample_period = read_in_range(*v, ranges::sample_period);
  if (const auto why = output_grid_violation(s.t_end, s.dt)) {
    if (const auto dt = o.get("dt")) dt->fail(*why);
    // Only an explicit t_end can undercut the default dt.
    if (s.dt > s.t_end)
      throw ScenarioError(join(f.path, "t_end"), "expected t_end >= dt (" + fmt(s.dt) + ", the default), got " + fmt(s.t_end));
    throw ScenarioError(join(f.path, "t_end"), *why);
  }
  return s;
}

/// `limits`: {"u_max": m/s^2 or "inf", "anti_windup": "none" | "observer"} (model.md section 12).
ActuatorLimits read_limits(const Field& f) {
  const Object o = read_object(f, {"u_max", "anti_windup"});
  ActuatorLimits l;
  if (const auto u = o.get("u_max")) l.u_max = read_u_max(*u);
  if (const auto aw = o.get("anti_windup")) {
    const std::string expected = "one of " + enum_choices<AntiWindup>(", ");
    if (!aw->value.is_string()) aw->fail("expected " + expected + ", got " + describe(aw->value));
    const auto scheme = parse_enum<AntiWindup>(aw->value.get<std::string>());
    if (!scheme) aw->fail("expected " + expected + ", got " + describe(aw->value));
    l.anti_windup = *scheme;
  }
  return l;
}

/// `inner_loop`: {"tau": s >= 0} (model.md section 12; 0: no lag).
InnerLoop read_inner_loop(const Field& f) {
  const Object o = read_object(f, {"tau"});
  InnerLoop l;
  if (const auto tau = o.get("tau")) l.tau = read_in_range(*tau, ranges::tau);
  return l;
}

/// A seed: a whole number 0 .. 2^64 - 1 (as the command line's seeds; 3.0 counts as 3 up to 2^53).
std::uint64_t read_seed(const Field& f) {
  const json& j = f.value;
  if (j.is_number_unsigned()) return j.get<std::uint64_t>();
  const std::string message = "expected a whole number 0 .. 18446744073709551615, got " + describe(j);
  if (j.is_number_integer()) f.fail(message);  // negative
  if (!j.is_number()) f.fail(message);
  const double x = j.get<double>();
  if (!(x >= 0.0 && x <= 0x1.0p53 && x == std::floor(x))) f.fail(message);
  return static_cast<std::uint64_t>(x);
}

/// `links`: {loss, policy, delay_samples, seed} (model.md section 11).
LinkSettings read_links(const Field& f) {
  const Object o = read_object(f, {"loss", "policy", "delay_samples", "seed"});
  LinkSettings l;
  if (const auto v = o.get("loss")) l.loss = read_in_range(*v, ranges::loss);
  if (const auto v = o.get("policy")) {
    const auto p = v->value.is_string() ? parse_enum<LossPolicy>(v->value.get<std::string>()) : std::nullopt;
    if (!p) v->fail("expected \"omit\" or \"hold\", got " + describe(v->value));
    l.policy = *p;
  }
  if (const auto v = o.get("delay_samples")) {
    const std::string expected = "a whole number of samples 0 .. " + std::to_string(ranges::delay_samples.hi);
    const int d = read_int(*v, 0, expected);
    if (static_cast<std::uint64_t>(d) > ranges::delay_samples.hi) v->fail("expected " + expected + ", got " + describe(v->value));
    l.delay_samples = d;
  }
  if (const auto v = o.get("seed")) l.seed = read_seed(*v);
  return l;
}

/// `noise`: {sigma_p, sigma_v, seed} (model.md section 12).
NoiseSettings read_noise(const Field& f) {
  const Object o = read_object(f, {"sigma_p", "sigma_v", "seed"});
  NoiseSettings n;
  if (const auto v = o.get("sigma_p")) n.sigma_p = read_in_range(*v, ranges::sigma_p);
  if (const auto v = o.get("sigma_v")) n.sigma_v = read_in_range(*v, ranges::sigma_v);
  if (const auto v = o.get("seed")) n.seed = read_seed(*v);
  return n;
}

bool is_control(char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; }

/// The name is printed in every report and summary: a control character (a newline, an escape
/// sequence) could forge an `error:` line or repaint the terminal, so it is refused.
std::string read_name(const Field& f) {
  if (!f.value.is_string() || f.value.get<std::string>().empty())
    f.fail("expected a non-empty string, got " + describe(f.value));
  const std::string name = f.value.get<std::string>();
  if (std::any_of(name.begin(), name.end(), is_control))
    f.fail("expected a name without control characters (newline, tab, escape), got one with " +
           std::to_string(std::count_if(name.begin(), name.end(), is_control)));
  return name;
}

/// The file's stem, its control characters (possible in file names) replaced by '?'.
std::string default_name(const std::string& source) {
  std::string stem = std::filesystem::path(source).stem().string();
  std::replace_if(stem.begin(), stem.end(), is_control, '?');
  return stem.empty() ? "scenario" : stem;
}

// ---------------------------------------------------------------- switching (model.md section 10)

/// An array of at most `max` entries (at least one).
void require_array(const Field& f, long long max, const std::string& what) {
  if (!f.value.is_array()) f.fail("expected an array of " + what + ", got " + describe(f.value));
  if (f.value.empty()) f.fail("expected at least one of " + what + ", got an empty array");
  if (static_cast<long long>(f.value.size()) > max)
    f.fail("expected at most " + std::to_string(max) + " " + what + ", got " + entries(f.value.size()));
}

std::string graph_names(const Switching& sw) {
  std::string out;
  const std::size_t shown = std::min<std::size_t>(sw.graphs.size(), 12);
  for (std::size_t g = 0; g < shown; ++g) out += (g ? ", " : "") + sw.graphs[g].name;
  return sw.graphs.size() > shown ? out + ", ..." : out;
}

std::vector<ScheduleEntry> read_schedule(const Field& f, const Switching& sw) {
  require_array(f, kMaxScheduleEntries, "schedule entries {\"t\": s, \"graph\": name}");
  std::vector<ScheduleEntry> out;
  for (std::size_t k = 0; k < f.value.size(); ++k) {
    const Field entry = f.at(k);
    const Object o = read_object(entry, {"t", "graph"});
    const Field t = o.required("t", "the time from which the graph holds, s");
    ScheduleEntry e;
    e.t = read_number(t);
    if (k == 0 && e.t != 0.0) t.fail("expected the first entry's t to be 0 (the signal starts at t = 0), got " + fmt(e.t));
    if (k > 0 && !(e.t > out.back().t))
      t.fail("expected t strictly increasing: greater than schedule[" + std::to_string(k - 1) + "].t = " +
             fmt(out.back().t) + ", got " + fmt(e.t));
    const Field g = o.required("graph", "the name of one of switching.graphs");
    if (!g.value.is_string()) g.fail("expected a graph name (a string), got " + describe(g.value));
    const std::string name = g.value.get<std::string>();
    const auto it = std::find_if(sw.graphs.begin(), sw.graphs.end(), [&](const SwitchingGraph& x) { return x.name == name; });
    if (it == sw.graphs.end()) g.fail("unknown graph name " + describe(g.value).substr(11) + " (graphs: " + graph_names(sw) + ")");
    e.graph = static_cast<std::size_t>(it - sw.graphs.begin());
    out.push_back(e);
  }
  return out;
}

RandomDwell read_random_dwell(const Field& f) {
  const Object o = read_object(f, {"dwell", "seed"});
  RandomDwell r;
  r.seed = 1;  // the default seed of every seeded feature
  const Field dwell = o.required("dwell", "the dwell time tau > 0, s");
  r.dwell = read_number(dwell);
  if (!(r.dwell > 0.0)) dwell.fail("expected a dwell time > 0, got " + fmt(r.dwell));
  if (const auto seed = o.get("seed")) {
    const json& j = seed->value;
    const std::string expected = "expected a seed: an integer in [0, 2^53], got " + describe(j);
    if (!j.is_number()) seed->fail(expected);
    if (j.is_number_unsigned()) r.seed = j.get<std::uint64_t>();
    else {
      const double x = j.get<double>();
      if (!(x >= 0.0 && x == std::floor(x) && x <= 9007199254740992.0)) seed->fail(expected);
      r.seed = static_cast<std::uint64_t>(x);
    }
  }
  return r;
}

/// The set of (from, to, weight), for comparing a graph with the top-level edges.
std::vector<std::tuple<int, int, double>> edge_set(const std::vector<Edge>& edges) {
  std::vector<std::tuple<int, int, double>> out;
  for (const Edge& e : edges) out.emplace_back(e.from, e.to, e.weight);
  std::sort(out.begin(), out.end());
  return out;
}

/// `switching`: graphs (unique names, edges as the top-level list), then a schedule (with an
/// optional period) or a random dwell; `edges` (if given) must equal one of the graphs.
std::shared_ptr<const Switching> read_switching(const Field& f, const Scenario& s, bool edges_given) {
  const Object o = read_object(f, {"graphs", "schedule", "period", "random"});
  auto sw = std::make_shared<Switching>();
  const Field graphs = o.required("graphs", "an array of graphs {\"name\": ..., \"edges\": [...]}");
  require_array(graphs, kMaxSwitchingGraphs, "graphs {\"name\": ..., \"edges\": [...]}");
  for (std::size_t k = 0; k < graphs.value.size(); ++k) {
    const Field g = graphs.at(k);
    const Object go = read_object(g, {"name", "edges"});
    SwitchingGraph graph;
    const Field name = go.required("name", "a unique non-empty name");
    graph.name = read_name(name);
    for (std::size_t j = 0; j < sw->graphs.size(); ++j)
      if (sw->graphs[j].name == graph.name)
        name.fail("duplicate graph name, also switching.graphs[" + std::to_string(j) + "]; names must be unique");
    graph.edges = read_edges(go.required("edges", "an array of edges {\"from\": j, \"to\": i, \"weight\": a}"), s);
    sw->graphs.push_back(std::move(graph));
  }
  const auto schedule = o.get("schedule");
  const auto period = o.get("period");
  const auto random = o.get("random");
  if (random && (schedule || period))
    random->fail(std::string("give either \"schedule\" (with an optional \"period\") or \"random\", not both; remove ") +
                 (schedule ? "\"schedule\"" : "\"period\"") + " or \"random\"");
  if (random) {
    sw->random = read_random_dwell(*random);
  } else {
    if (!schedule)
      f.fail("expected \"schedule\" (an array of {\"t\": s, \"graph\": name}) or \"random\" ({\"dwell\": s, \"seed\": n})");
    sw->schedule = read_schedule(*schedule, *sw);
    if (period) {
      const double P = read_number(*period);
      if (!(P > sw->schedule.back().t))
        period->fail("expected a period beyond the last t (" + fmt(sw->schedule.back().t) + "), got " + fmt(P));
      sw->period = P;
    }
  }
  if (edges_given) {
    const auto mine = edge_set(s.edges);
    for (std::size_t g = 0; g < sw->graphs.size() && !sw->static_graph; ++g)
      if (edge_set(sw->graphs[g].edges) == mine) sw->static_graph = g;
    if (!sw->static_graph)
      throw ScenarioError("edges", "expected the static graph to equal one of switching.graphs (" + graph_names(*sw) +
                                       ") as a set of edges; omit \"edges\" or copy one of the graphs");
  }
  return sw;
}

}  // namespace

// ---------------------------------------------------------------- public API

std::string Drone::json_path() const {
  return "drones[" + std::to_string(file_index) + "] (id " + std::to_string(id) + ")";
}

Eigen::VectorXd InitialValues::value(std::size_t index, Eigen::Index size) const {
  if (per_drone.empty()) return Eigen::VectorXd::Constant(size, fill);
  const Eigen::VectorXd& v = per_drone.at(index);
  if (v.size() != size)
    throw ScenarioError(index < entry_paths.size() ? entry_paths[index] : "initial",
                        "expected " + entries(static_cast<std::size_t>(size)) +
                            " (this drone's state dimension), got " + entries(static_cast<std::size_t>(v.size())));
  return v;
}

int Scenario::index_of(int id) const {
  // Drones are sorted by id; the linear fallback serves hand-built, unsorted scenarios.
  const auto it = std::lower_bound(drones.begin(), drones.end(), id,
                                   [](const Drone& d, int value) { return d.id < value; });
  if (it != drones.end() && it->id == id) return static_cast<int>(it - drones.begin());
  for (std::size_t i = 0; i < drones.size(); ++i)
    if (drones[i].id == id) return static_cast<int>(i);
  return -1;
}

const DesignSpec& Scenario::design_for(std::size_t index) const {
  const Drone& drone = drones.at(index);
  return drone.design ? *drone.design : design;
}

Scenario parse_scenario(std::string_view text, const std::string& source) {
  const json root = parse_json(text, source);
  if (!root.is_object())
    throw ScenarioError("", source + ": expected a JSON object at the top level, got " + describe(root));
  const Object o = read_object(
      Field{root, ""}, {"name", "target", "drones", "edges", "gains", "design", "initial", "simulation", "links", "noise", "switching", "limits", "inner_loop"});
  Scenario s;
  const auto name = o.get("name");
  s.name = name ? read_name(*name) : default_name(source);
  s.target = read_target(o.required("target", "an object {\"order\": n, \"state0\": [...]}"));
  std::vector<DroneDesignBlock> drone_designs;
  s.drones = read_drones(o.required("drones", "a non-empty array of drones"), drone_designs);
  const auto switching = o.get("switching");
  const auto edges = o.get("edges");
  // With "switching" the static graph may be omitted (extensions.md section 3).
  if (edges || !switching)
    s.edges = read_edges(o.required("edges", "an array of edges {\"from\": j, \"to\": i, \"weight\": a}"), s);
  if (switching) s.switching = read_switching(*switching, s, edges.has_value());
  s.gains = read_gains(o.required("gains", "an object {\"mu_eta\": ..., \"mu_theta\": ...}"));
  s.design = read_design(o.required("design", "an object {\"controller_poles\": [...], \"observer_poles\": [...]}"));
  for (const DroneDesignBlock& block : drone_designs)
    s.drones[static_cast<std::size_t>(s.index_of(block.id))].design = complete_design(block, s.design);
  if (const auto initial = o.get("initial")) read_initial(*initial, s);
  if (const auto simulation = o.get("simulation")) s.simulation = read_simulation(*simulation);
  if (const auto links = o.get("links")) s.links = read_links(*links);
  if (const auto noise = o.get("noise")) s.noise = read_noise(*noise);
  if (const auto limits = o.get("limits")) s.limits = read_limits(*limits);
  if (const auto inner = o.get("inner_loop")) s.inner_loop = read_inner_loop(*inner);
  return s;
}

Scenario load_scenario(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw ScenarioError("", path + ": cannot read the scenario: it is a directory, not a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ScenarioError("", path + ": cannot read the scenario: " + std::generic_category().message(errno));
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw ScenarioError("", path + ": cannot read the scenario: read error");
  return parse_scenario(text.str(), path);
}

Scenario paper_scenario() { return parse_scenario(embedded_paper_scenario(), "embedded paper-sec4"); }

}  // namespace formpursuit
