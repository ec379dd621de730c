#include "neuroservo/control/gains_update.hpp"

#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>
#include <stdexcept>

namespace neuroservo::control {

std::string to_string(TuningStage stage) {
  return kTuningStageValues.at(static_cast<std::size_t>(stage));
}

TuningStage tuning_stage_from_string(const std::string& name) {
  for (std::size_t i = 0; i < kTuningStageValues.size(); ++i)
    if (kTuningStageValues[i] == name) return static_cast<TuningStage>(i);
  std::string allowed;
  for (const auto& v : kTuningStageValues) allowed += (allowed.empty() ? "" : ", ") + v;
  throw std::invalid_argument("tuning stage must be one of [" + allowed + "], got '" + name + "'");
}

namespace {

struct Key {
  std::string section, name;
};

std::vector<Key> keys_of(TuningStage stage) {
  switch (stage) {
    case TuningStage::repulsion: return {{"repulsion", "K_rs"}, {"repulsion", "K_rd"}};
    case TuningStage::baseline: return {{"baseline", "k_s"}, {"baseline", "k_d"}};
    case TuningStage::attraction: return {{"attraction", "K_ap"}, {"attraction", "K_ai"}};
    case TuningStage::predictive: return {{"predictive", "K_ar"}};
  }
  throw std::invalid_argument("unknown tuning stage");
}

/// The lines of `text`, each with its '\n' (the last one without, if the text lacks it).
std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t from = 0;
  while (from < text.size()) {
    const std::size_t nl = text.find('\n', from);
    const std::size_t to = nl == std::string::npos ? text.size() : nl + 1;
    lines.push_back(text.substr(from, to - from));
    from = to;
  }
  return lines;
}

std::size_t indent(const std::string& line) {
  const std::size_t n = line.find_first_not_of(' ');
  return n == std::string::npos ? line.size() : n;
}

/// Blank or comment only: neither starts nor continues a value.
bool is_filler(const std::string& line) {
  const std::size_t n = indent(line);
  return n == line.size() || line[n] == '#' || line[n] == '\n' || line[n] == '\r';
}

bool starts_key(const std::string& line, std::size_t at, const std::string& name) {
  return line.compare(at, name.size() + 1, name + ":") == 0;
}

/// Lines [first, last) of the key, and the indentation of its section's entries: the key's line
/// and the lines that continue its value (more indented, or a block sequence "- " at the key's
/// own indentation). nullopt when the section or the key is not laid out so.
struct Span {
  std::size_t first = 0, last = 0, indent = 0;
};
std::optional<Span> find_key(const std::vector<std::string>& lines, const Key& key) {
  std::size_t i = 0;
  while (i < lines.size() && !(indent(lines[i]) == 0 && starts_key(lines[i], 0, key.section))) ++i;
  if (i == lines.size()) return std::nullopt;
  std::size_t end = i + 1;
  while (end < lines.size() && (is_filler(lines[end]) || indent(lines[end]) > 0)) ++end;
  std::optional<std::size_t> entry_indent;
  for (std::size_t j = i + 1; j < end; ++j) {
    if (is_filler(lines[j])) continue;
    if (!entry_indent) entry_indent = indent(lines[j]);
    if (indent(lines[j]) != *entry_indent || !starts_key(lines[j], *entry_indent, key.name))
      continue;
    Span s{j, j + 1, *entry_indent};
    while (s.last < end && !is_filler(lines[s.last]) &&
           (indent(lines[s.last]) > s.indent ||
            (indent(lines[s.last]) == s.indent && lines[s.last][s.indent] == '-')))
      ++s.last;
    return s;
  }
  return std::nullopt;
}

std::string join(const std::vector<std::string>& lines) {
  std::string out;
  for (const auto& l : lines) out += l;
  return out;
}

}  // namespace

std::vector<std::string> owned_keys(TuningStage stage) {
  std::vector<std::string> out;
  for (const Key& k : keys_of(stage)) out.push_back(k.section + "." + k.name);
  return out;
}

std::string update_gains_text(const std::string& text, TuningStage stage,
                              const ControlGains& tuned,
                              const std::vector<std::string>& provenance,
                              const std::string& source) {
  parse_gains(text, source);  // a stage updates a valid gains file only
  std::ostringstream fresh_text;
  write_gains_yaml(fresh_text, tuned, "");
  const std::vector<std::string> fresh = split_lines(fresh_text.str());
  std::vector<std::string> lines = split_lines(text);
  if (!lines.empty() && lines.back().back() != '\n') lines.back() += '\n';

  for (const Key& key : keys_of(stage)) {
    const std::optional<Span> old = find_key(lines, key);
    if (!old)
      throw std::invalid_argument(source + ": " + key.section + "." + key.name +
                                  ": not found as a line '" + key.name + ":' under '" +
                                  key.section + ":' (block layout, as write_gains_yaml writes it)");
    const std::optional<Span> now = find_key(fresh, key);
    if (!now) throw std::logic_error("write_gains_yaml wrote no " + key.section + "." + key.name);
    std::vector<std::string> repl;
    for (std::size_t j = now->first; j < now->last; ++j)  // in the file's own indentation
      repl.push_back(std::string(old->indent, ' ') + fresh[j].substr(now->indent));
    lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(old->first),
                lines.begin() + static_cast<std::ptrdiff_t>(old->last));
    lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(old->first), repl.begin(),
                 repl.end());
  }

  const std::string prefix = "# " + to_string(stage) + ":";
  std::optional<std::size_t> at;
  for (std::size_t j = 0; j < lines.size();) {
    if (lines[j].compare(0, prefix.size(), prefix) == 0) {
      if (!at) at = j;
      lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(j));
    } else {
      ++j;
    }
  }
  if (!at) {
    at = 0;
    while (*at < lines.size() && lines[*at].compare(0, 1, "#") == 0) ++*at;
  }
  std::vector<std::string> comment;
  for (const std::string& p : provenance) {
    std::istringstream in(p);
    for (std::string l; std::getline(in, l);) comment.push_back(prefix + " " + l + "\n");
  }
  lines.insert(lines.begin() + static_cast<std::ptrdiff_t>(*at), comment.begin(), comment.end());

  std::string out = join(lines);
  parse_gains(out, source);
  return out;
}

void update_gains_file(const std::string& path, TuningStage stage, const ControlGains& tuned,
                       const std::vector<std::string>& provenance) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read gains file '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string out = update_gains_text(ss.str(), stage, tuned, provenance, path);
  const std::string part = path + ".part";
  {
    std::ofstream f(part);
    if (!f) throw std::runtime_error("cannot write '" + part + "'");
    f << out;
    f.close();
    if (!f) throw std::runtime_error("failed writing '" + part + "'");
  }
  std::filesystem::rename(part, path);
}

}  // namespace neuroservo::control
