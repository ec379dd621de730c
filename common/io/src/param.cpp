#include "neuroservo/io/param.hpp"

namespace neuroservo::io {

namespace detail {

std::string list_text(const std::vector<std::string>& items) {
  std::string out;
  for (const auto& i : items) out += (out.empty() ? "" : ", ") + i;
  return out;
}

std::string list_type(std::size_t n, bool integer) {
  const std::string what = integer ? "integer" : "number";
  if (n == 0) return "a list of " + what + "s";
  std::string s = "a list of ";
  s += std::to_string(n);
  s += " " + what + (n == 1 ? "" : "s");
  return s;
}

std::string rows_type(std::size_t rows, std::size_t cols, bool integer, bool diagonal) {
  const std::string what = integer ? " integers" : " numbers";
  std::string s = std::to_string(rows);
  s += " rows of ";
  s += std::to_string(cols);
  s += what;
  if (!diagonal) return s;
  std::string d = std::to_string(rows);
  d += what + " (diagonal) or " + s;
  return d;
}

std::string not_one_of(const std::vector<std::string>& choices, const std::string& got) {
  return "must be one of [" + list_text(choices) + "], got '" + got + "'";
}

}  // namespace detail

std::string format_docs(const std::vector<KeyDoc>& docs) {
  std::string out;
  for (const auto& d : docs) {
    out += d.key + ": " + d.type + ", default " + d.fallback + ", " + d.allowed;
    if (!d.unit.empty()) out += " [" + d.unit + "]";
    if (!d.doc.empty()) out += ": " + d.doc;
    out += "\n";
  }
  return out;
}

}  // namespace neuroservo::io
