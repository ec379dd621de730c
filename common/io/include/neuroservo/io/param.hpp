#pragma once
/// @file param.hpp
/// One declaration per parameter. A `Spec` gives a key its allowed range (or values), unit and
/// doc; a `Table` binds specs to the fields of one Params struct. The same table serves
///  (a) the class's own check: `table.check(params)` throws ParamError (a std::invalid_argument)
///      "<Owner>.<key> must be in [lo, hi], got v";
///  (b) the config reader: `table.read(cfg, params)` reads every key with the same spec, so its
///      error names the file, the full key path and the same range;
///  (c) key documentation: `table.docs()` lists each key with its default, range, unit and doc, and
///      every read through a spec is recorded in ConfigReader::documented().
/// So a range is written once, next to its Params, instead of in the header, the config reader
/// and the class's check.
///
/// Value types: bool, integers, floating point, std::string (optionally one of `choices`), enums
/// (by name: `choices` in enum order), fixed-size Eigen vectors and matrices and std::array of
/// numbers (the range applies to every entry; a `rule` to the whole value), std::vector of
/// numbers or names (any length) and std::optional of any of these (absent: unset).
#include <Eigen/Core>

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <typeindex>
#include <vector>

#include "neuroservo/io/config.hpp"

namespace neuroservo::io {

/// A condition on a whole value beyond the range of its entries (e.g. a positive definite gain).
template <class T>
struct Rule {
  std::string text;                 ///< what it requires, as in "must <text>" ("have rank 3")
  bool (*ok)(const T&) = nullptr;   ///< null: no rule
};

/// The declaration of one parameter.
template <class T>
struct Spec {
  std::string key;                   ///< the config key (and the name in check messages)
  Range range{};                     ///< numbers: the value; vectors and matrices: every entry
  std::string unit;                  ///< "µm", "s", "1/s", ... ("" for none)
  std::string doc;                   ///< what it does, briefly
  std::vector<std::string> choices;  ///< strings: the allowed values (empty: any); enums: names
  Rule<T> rule{};                    ///< beyond the range: a condition on the whole value
  bool diagonal = false;             ///< square matrices: a list of n numbers is the diagonal

  Spec() = default;
  /// A number, vector or matrix: `range` for the value (every entry), optionally a rule.
  Spec(std::string k, Range r, std::string u, std::string d, Rule<T> whole = {},
       bool diagonal_ok = false)
      : key(std::move(k)), range(r), unit(std::move(u)), doc(std::move(d)),
        rule(std::move(whole)), diagonal(diagonal_ok) {}
  /// A string or enum that must be one of `allowed` (enums: names in enum order).
  Spec(std::string k, std::vector<std::string> allowed, std::string d)
      : key(std::move(k)), doc(std::move(d)), choices(std::move(allowed)) {}
  /// A value without a range (bool, free text).
  Spec(std::string k, std::string d) : key(std::move(k)), doc(std::move(d)) {}

  /// The same declaration under another key and doc (one range, two keys, e.g. K_ap and K_ai).
  Spec renamed(std::string new_key, std::string new_doc) const {
    Spec s = *this;
    s.key = std::move(new_key);
    s.doc = std::move(new_doc);
    return s;
  }
};

namespace detail {

template <class T> struct is_std_array : std::false_type {};
template <class E, std::size_t N> struct is_std_array<std::array<E, N>> : std::true_type {};
template <class T> struct is_std_vector : std::false_type {};
template <class E, class A> struct is_std_vector<std::vector<E, A>> : std::true_type {};
template <class T> struct is_optional : std::false_type {};
template <class V> struct is_optional<std::optional<V>> : std::true_type {};
template <class T> struct is_eigen_fixed : std::false_type {};
template <class S, int R, int C, int O, int MR, int MC>
struct is_eigen_fixed<Eigen::Matrix<S, R, C, O, MR, MC>> : std::bool_constant<(R > 0 && C > 0)> {};

template <class T>
inline constexpr bool is_number_v = std::is_arithmetic_v<T> && !std::is_same_v<T, bool>;

/// What a violated check says: `where` is an entry suffix ("[1]", "[0][2]") or "".
struct Problem {
  std::string where;
  std::string what;
};

std::string list_text(const std::vector<std::string>& items);  // "a, b, c"

/// "a list of 3 numbers" (n = 0: any length), "3 rows of 3 numbers", with the diagonal form.
std::string list_type(std::size_t n, bool integer);
std::string rows_type(std::size_t rows, std::size_t cols, bool integer, bool diagonal);

template <class T>
std::string type_name(const Spec<T>& s) {
  if constexpr (std::is_same_v<T, bool>) {
    return "boolean";
  } else if constexpr (std::is_enum_v<T> || std::is_same_v<T, std::string>) {
    return "text";
  } else if constexpr (is_number_v<T>) {
    return std::is_integral_v<T> ? "integer" : "number";
  } else if constexpr (is_eigen_fixed<T>::value) {
    constexpr int R = T::RowsAtCompileTime, C = T::ColsAtCompileTime;
    const bool integer = std::is_integral_v<typename T::Scalar>;
    if constexpr (R == 1 || C == 1) return list_type(R * C, integer);
    else return rows_type(R, C, integer, s.diagonal && R == C);
  } else if constexpr (is_std_array<T>::value) {
    return list_type(std::tuple_size_v<T>, std::is_integral_v<typename T::value_type>);
  } else if constexpr (is_std_vector<T>::value) {
    if constexpr (std::is_same_v<typename T::value_type, std::string>) return "a list of names";
    else return list_type(0, std::is_integral_v<typename T::value_type>);
  } else {
    static_assert(sizeof(T) == 0, "io::Spec: unsupported value type");
  }
}

template <class T>
bool entry_integral() {
  if constexpr (is_eigen_fixed<T>::value) return std::is_integral_v<typename T::Scalar>;
  else if constexpr (is_std_array<T>::value || is_std_vector<T>::value)
    return std::is_integral_v<typename T::value_type>;
  else return std::is_integral_v<T>;
}

template <class T>
inline constexpr bool is_name_list_v = false;
template <>
inline constexpr bool is_name_list_v<std::vector<std::string>> = true;

template <class T>
std::string allowed_text(const Spec<T>& s) {
  std::string a;
  if constexpr (std::is_same_v<T, bool>) {
    a = "true or false";
  } else if constexpr (std::is_enum_v<T> || std::is_same_v<T, std::string>) {
    a = s.choices.empty() ? "any text" : "one of [" + list_text(s.choices) + "]";
  } else if constexpr (is_number_v<T>) {
    a = s.range.text(std::is_integral_v<T>);
  } else if constexpr (is_name_list_v<T>) {
    a = "any names";
  } else {
    a = "each " + s.range.text(entry_integral<T>());
  }
  if (s.rule.ok) a += "; must " + s.rule.text;
  return a;
}

template <class T>
std::string value_text(const T& v, const Spec<T>& s) {
  if constexpr (std::is_same_v<T, bool>) {
    return v ? "true" : "false";
  } else if constexpr (std::is_enum_v<T>) {
    const auto i = static_cast<std::size_t>(v);
    return i < s.choices.size() ? s.choices[i] : std::to_string(i);
  } else if constexpr (std::is_same_v<T, std::string>) {
    return v;
  } else if constexpr (is_number_v<T>) {
    if constexpr (std::is_integral_v<T>) return std::to_string(v);
    else return format_number(static_cast<double>(v));
  } else if constexpr (is_eigen_fixed<T>::value) {
    std::string out = "[";
    if constexpr (T::RowsAtCompileTime == 1 || T::ColsAtCompileTime == 1) {
      for (int i = 0; i < v.size(); ++i) out += (i ? ", " : "") + format_number(double(v(i)));
    } else {
      for (int i = 0; i < v.rows(); ++i) {
        out += i ? ", [" : "[";
        for (int j = 0; j < v.cols(); ++j) out += (j ? ", " : "") + format_number(double(v(i, j)));
        out += "]";
      }
    }
    return out + "]";
  } else if constexpr (is_name_list_v<T>) {
    return "[" + list_text(v) + "]";
  } else {
    std::string out = "[";
    for (std::size_t i = 0; i < v.size(); ++i) out += (i ? ", " : "") + format_number(double(v[i]));
    return out + "]";
  }
}

/// "must be one of [a, b], got 'v'".
std::string not_one_of(const std::vector<std::string>& choices, const std::string& got);

/// One scalar entry; a whole number beyond an integer type's limits is reported against `range`.
template <class E>
E parse_entry(const ConfigReader& cfg, const std::string& key, const YAML::Node& n,
              const Range& range) {
  if constexpr (std::is_same_v<E, std::string>) {
    if (!n.IsScalar()) cfg.fail(key, "must be a name, got '" + YAML::Dump(n) + "'");
    return n.Scalar();
  } else {
    return parse_number<E>(cfg, key, n, range);
  }
}

/// The YAML value of `key` as a T; a wrong type or shape fails naming the key (ranges: problem()).
template <class T>
T parse(const ConfigReader& cfg, const std::string& key, const YAML::Node& n, const Spec<T>& s) {
  if constexpr (std::is_same_v<T, bool>) {
    try {
      if (n.IsScalar()) return n.as<bool>();
    } catch (const YAML::Exception&) {
    }
    cfg.fail(key, "must be true or false, got '" + (n.IsScalar() ? n.Scalar() : YAML::Dump(n)) +
                      "'");
  } else if constexpr (std::is_enum_v<T> || std::is_same_v<T, std::string>) {
    if (!n.IsScalar()) cfg.fail(key, "must be text, got '" + YAML::Dump(n) + "'");
    const std::string v = n.Scalar();
    if constexpr (std::is_enum_v<T>) {
      for (std::size_t i = 0; i < s.choices.size(); ++i)
        if (s.choices[i] == v) return static_cast<T>(i);
      cfg.fail(key, not_one_of(s.choices, v));
    } else {
      return v;
    }
  } else if constexpr (is_number_v<T>) {
    return parse_entry<T>(cfg, key, n, s.range);
  } else if constexpr (is_eigen_fixed<T>::value) {
    using E = typename T::Scalar;
    constexpr int R = T::RowsAtCompileTime, C = T::ColsAtCompileTime;
    const std::string shape = "must be " + type_name(s);
    T m;
    if constexpr (R == 1 || C == 1) {
      if (!n.IsSequence() || n.size() != std::size_t(R * C)) cfg.fail(key, shape);
      for (int i = 0; i < R * C; ++i)
        m(i) = parse_entry<E>(cfg, key + index_suffix(i), n[i], s.range);
    } else {
      if (!n.IsSequence() || n.size() != std::size_t(R)) cfg.fail(key, shape);
      if (s.diagonal && R == C && n[0].IsScalar()) {
        m.setZero();
        for (int i = 0; i < R; ++i)
          m(i, i) = parse_entry<E>(cfg, key + index_suffix(i), n[i], s.range);
        return m;
      }
      for (int i = 0; i < R; ++i) {
        if (!n[i].IsSequence() || n[i].size() != std::size_t(C)) cfg.fail(key, shape);
        for (int j = 0; j < C; ++j) {
          m(i, j) = parse_entry<E>(cfg, key + index_suffix(i, j), n[i][j], s.range);
        }
      }
    }
    return m;
  } else if constexpr (is_std_array<T>::value || is_std_vector<T>::value) {
    using E = typename T::value_type;
    T a{};
    if (!n.IsSequence()) cfg.fail(key, "must be " + type_name(s));
    if constexpr (is_std_array<T>::value) {
      if (n.size() != a.size()) cfg.fail(key, "must be " + type_name(s));
    } else {
      a.resize(n.size());
    }
    for (std::size_t i = 0; i < a.size(); ++i)
      a[i] = parse_entry<E>(cfg, key + index_suffix(i), n[i], s.range);
    return a;
  }
}

/// The first check `v` fails, if any: the range (each entry), the choices, then the rule.
template <class T>
std::optional<Problem> problem(const T& v, const Spec<T>& s) {
  if constexpr (is_number_v<T>) {
    if (!s.range.contains(static_cast<double>(v)))
      return Problem{"", s.range.violation(static_cast<double>(v), std::is_integral_v<T>)};
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!s.choices.empty()) {
      bool ok = false;
      for (const auto& c : s.choices) ok = ok || c == v;
      if (!ok) return Problem{"", not_one_of(s.choices, v)};
    }
  } else if constexpr (std::is_enum_v<T>) {
    if (static_cast<std::size_t>(v) >= s.choices.size())
      return Problem{"", not_one_of(s.choices, std::to_string(static_cast<long long>(v)))};
  } else if constexpr (is_eigen_fixed<T>::value) {
    const bool integral = std::is_integral_v<typename T::Scalar>;
    for (int i = 0; i < v.rows(); ++i) {
      for (int j = 0; j < v.cols(); ++j) {
        const double x = static_cast<double>(v(i, j));
        if (s.range.contains(x)) continue;
        const bool vec = T::RowsAtCompileTime == 1 || T::ColsAtCompileTime == 1;
        const std::string where = vec ? index_suffix(i + j) : index_suffix(i, j);
        return Problem{where, s.range.violation(x, integral)};
      }
    }
  } else if constexpr ((is_std_array<T>::value || is_std_vector<T>::value) && !is_name_list_v<T>) {
    for (std::size_t i = 0; i < v.size(); ++i) {
      const double x = static_cast<double>(v[i]);
      if (!s.range.contains(x))
        return Problem{index_suffix(i),
                       s.range.violation(x, std::is_integral_v<typename T::value_type>)};
    }
  }
  if (s.rule.ok && !s.rule.ok(v)) return Problem{"", "must " + s.rule.text};
  return std::nullopt;
}

template <class V>
Spec<V> inner_spec(const Spec<std::optional<V>>& s) {
  Spec<V> v(s.key, s.range, s.unit, s.doc, {}, s.diagonal);
  v.choices = s.choices;
  return v;
}

template <class T>
KeyDoc key_doc(const Spec<T>& s, const std::string& full_key, const T* fallback) {
  KeyDoc d;
  d.key = full_key;
  d.unit = s.unit;
  d.doc = s.doc;
  if constexpr (is_optional<T>::value) {
    const auto in = inner_spec(s);
    d.type = type_name(in);
    d.allowed = allowed_text(in);
    d.fallback = !fallback ? "required" : *fallback ? value_text(**fallback, in) : "unset";
  } else {
    d.type = type_name(s);
    d.allowed = allowed_text(s);
    d.fallback = fallback ? value_text(*fallback, s) : "required";
  }
  return d;
}

template <class T>
T read_value(ConfigReader& cfg, const Spec<T>& s, const YAML::Node& n) {
  if constexpr (is_optional<T>::value) {
    using V = typename T::value_type;
    return T(read_value<V>(cfg, inner_spec(s), n));
  } else {
    T v = parse(cfg, s.key, n, s);
    if (auto p = problem(v, s)) cfg.fail(s.key + p->where, p->what);
    return v;
  }
}

}  // namespace detail

/// Reads `spec.key` from `cfg` (absent: `fallback`), checked against the spec; errors name the
/// file, the full key and the allowed values. The key is documented in cfg.documented().
template <class T>
T read(ConfigReader& cfg, const Spec<T>& spec, const T& fallback) {
  cfg.document(detail::key_doc(spec, cfg.full_key(spec.key), &fallback));
  const auto n = cfg.raw(spec.key);
  if (!n) return fallback;
  return detail::read_value(cfg, spec, *n);
}

/// As read(), but the key must be present.
template <class T>
T require(ConfigReader& cfg, const Spec<T>& spec) {
  cfg.document(detail::key_doc<T>(spec, cfg.full_key(spec.key), nullptr));
  const auto n = cfg.raw(spec.key);
  if (!n) cfg.fail(spec.key, "is required");
  return detail::read_value(cfg, spec, *n);
}

/// Documents a key whose value is parsed by hand (cfg.raw()), e.g. one that is a name or a list.
template <class T>
void document(ConfigReader& cfg, const Spec<T>& spec, const T& fallback) {
  cfg.document(detail::key_doc(spec, cfg.full_key(spec.key), &fallback));
}

/// The class-side check of one value: throws ParamError "<owner>.<key> must be ..., got ...".
template <class T>
void check(const T& v, const Spec<T>& spec, const std::string& owner) {
  if constexpr (detail::is_optional<T>::value) {
    if (v) check(*v, detail::inner_spec(spec), owner);
  } else {
    if (auto p = detail::problem(v, spec)) {
      throw ParamError(join_key(join_key(owner, spec.key), p->where), p->what);
    }
  }
}

/// Marks a Param that the class checks but no config file sets (Table::read and docs skip it).
struct CheckOnly {};
inline constexpr CheckOnly check_only{};

/// The field's name in the class's check messages where it differs from the file's key.
struct FieldName {
  std::string name;
};

/// One parameter of Params struct S: a spec bound to a field (a member pointer, or a callable
/// S& -> T& for a nested field), optionally in a sub-section of the file.
template <class S>
class Param {
 public:
  template <class M>
  using value_of = std::remove_cvref_t<std::invoke_result_t<M, S&>>;

  template <class M>
  Param(M field, Spec<value_of<M>> spec, std::string section = {})
      : impl_(std::make_shared<Typed<value_of<M>, M>>(std::move(field), std::move(spec))),
        section_(std::move(section)) {}
  template <class M>
  Param(CheckOnly, M field, Spec<value_of<M>> spec) : Param(std::move(field), std::move(spec)) {
    config_key_ = false;
  }
  /// A file key named otherwise in the struct: the check says "<Owner>.<field.name>".
  template <class M>
  Param(M field, Spec<value_of<M>> spec, FieldName name)
      : impl_(std::make_shared<Typed<value_of<M>, M>>(std::move(field), std::move(spec),
                                                      std::move(name.name))) {}

  const std::string& key() const { return impl_->key(); }
  const std::string& section() const { return section_; }
  /// false: checked by the class only, not read from a file.
  bool config_key() const { return config_key_; }
  /// Reads this key into s (absent: s keeps its value, or "is required").
  void read(ConfigReader& cfg, S& s, bool required) const { impl_->read(cfg, s, required); }
  /// The class-side check; a sectioned key is named "<owner>.<section>.<key>".
  void check(const S& s, const std::string& owner) const {
    impl_->check(s, join_key(owner, section_));
  }
  KeyDoc doc(const S& defaults) const {
    KeyDoc d = impl_->doc(defaults);
    d.key = join_key(section_, d.key);
    return d;
  }
  /// The declaration, for a field of another struct that takes the same values.
  template <class T>
  const Spec<T>& spec() const {
    const void* p = impl_->spec(std::type_index(typeid(T)));
    if (!p) throw std::logic_error("io::Param '" + key() + "' is not of the requested type");
    return *static_cast<const Spec<T>*>(p);
  }

 private:
  struct Impl {
    virtual ~Impl() = default;
    virtual const std::string& key() const = 0;
    virtual void read(ConfigReader& cfg, S& s, bool required) const = 0;
    virtual void check(const S& s, const std::string& owner) const = 0;
    virtual KeyDoc doc(const S& defaults) const = 0;
    virtual const void* spec(std::type_index t) const = 0;
  };
  template <class T, class M>
  struct Typed final : Impl {
    Typed(M f, Spec<T> s, std::string field_name = {})
        : field(std::move(f)), sp(std::move(s)),
          check_sp(field_name.empty() ? sp : sp.renamed(std::move(field_name), sp.doc)) {}
    T& at(S& s) const { return std::invoke(field, s); }
    const T& at(const S& s) const { return std::invoke(field, const_cast<S&>(s)); }
    const std::string& key() const override { return sp.key; }
    void read(ConfigReader& cfg, S& s, bool required) const override {
      T& v = at(s);
      v = required ? io::require(cfg, sp) : io::read(cfg, sp, static_cast<const T&>(v));
    }
    void check(const S& s, const std::string& owner) const override {
      io::check(at(s), check_sp, owner);
    }
    KeyDoc doc(const S& defaults) const override {
      return detail::key_doc(sp, sp.key, &at(defaults));
    }
    const void* spec(std::type_index t) const override {
      return t == std::type_index(typeid(T)) ? &sp : nullptr;
    }
    M field;
    Spec<T> sp;
    Spec<T> check_sp;  ///< sp under the field's name
  };
  std::shared_ptr<const Impl> impl_;
  std::string section_;
  bool config_key_ = true;
};

/// Every declared parameter of Params struct S.
template <class S>
struct Table {
  std::string owner;  ///< names the struct in check messages, e.g. "RepulsionParams"
  std::vector<Param<S>> params;

  /// The class's check: throws ParamError "<owner>.<key> must be ..., got ..." for the first
  /// field outside its declaration.
  void check(const S& s) const { check(s, owner); }
  void check(const S& s, const std::string& owner_name) const {
    for (const auto& p : params) p.check(s, owner_name);
  }
  /// The config reader: every key from cfg (those with a section from that sub-section, which is
  /// then finished). Absent keys keep s's value, or fail when `required`. Does not finish cfg.
  void read(ConfigReader& cfg, S& s, bool required = false) const {
    std::vector<std::pair<std::string, ConfigReader>> sections;
    for (const auto& p : params) {
      if (!p.config_key()) continue;
      if (p.section().empty()) {
        p.read(cfg, s, required);
        continue;
      }
      auto it = sections.begin();
      while (it != sections.end() && it->first != p.section()) ++it;
      if (it == sections.end()) {
        sections.emplace_back(p.section(), cfg.section(p.section(), !required));
        it = sections.end() - 1;
      }
      p.read(it->second, s, required);
    }
    for (const auto& [name, sec] : sections) sec.finish();
  }
  /// Key documentation: each config key with its default (from `defaults`), range, unit and doc.
  std::vector<KeyDoc> docs(const S& defaults = S{}) const {
    std::vector<KeyDoc> out;
    for (const auto& p : params)
      if (p.config_key()) out.push_back(p.doc(defaults));
    return out;
  }
  /// The declaration of `key`, for a field of another struct that takes the same values.
  template <class T>
  const Spec<T>& spec(const std::string& key) const {
    for (const auto& p : params)
      if (p.key() == key) return p.template spec<T>();
    throw std::logic_error("io::Table " + owner + ": no key '" + key + "'");
  }
};

/// Key documentation as text, one key a line: "key: type, default D, allowed A [unit]: doc".
std::string format_docs(const std::vector<KeyDoc>& docs);

}  // namespace neuroservo::io
