#include "core/config/config_reader.h"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

#include <fmt/format.h>

#include "core/common/error.h"
#include "core/common/text_parse.h"

namespace devo {
namespace {

void Flatten(const YAML::Node& node, const std::string& prefix, const std::filesystem::path& name,
             std::vector<std::string>* order,
             std::map<std::string, std::vector<std::string>>* values,
             std::map<std::string, std::pair<bool, int>>* info) {
  const int line = node.Mark().line + 1;
  if (node.IsMap()) {
    for (const auto& kv : node) {
      if (!kv.first.IsScalar())
        throw ConfigError(name, kv.first.Mark().line + 1, "keys must be plain words");
      const std::string key = kv.first.Scalar();
      if (key.empty() || key.find('.') != std::string::npos) {
        throw ConfigError(name, kv.first.Mark().line + 1,
                          fmt::format("key '{}' is empty or contains a dot", key));
      }
      std::string full = prefix;
      if (!full.empty()) full += '.';
      full += key;
      if (values->count(full) != 0 || info->count(full) != 0) {
        throw ConfigError(name, kv.first.Mark().line + 1,
                          fmt::format("key '{}' given twice", full));
      }
      if (kv.second.IsMap()) {
        (*info)[full] = {false, -1};  // a section: remembered only to catch duplicates
        Flatten(kv.second, full, name, order, values, info);
        continue;
      }
      const int value_line = kv.first.Mark().line + 1;
      std::vector<std::string> items;
      bool is_list = false;
      if (kv.second.IsSequence()) {
        is_list = true;
        for (const auto& item : kv.second) {
          if (!item.IsScalar()) {
            throw ConfigError(name, item.Mark().line + 1,
                              fmt::format("'{}': list items must be plain values", full));
          }
          items.push_back(item.Scalar());
        }
      } else if (kv.second.IsScalar()) {
        items.push_back(kv.second.Scalar());
      } else if (kv.second.IsNull()) {
        throw ConfigError(name, value_line, fmt::format("'{}' has no value", full));
      } else {
        throw ConfigError(name, value_line, fmt::format("'{}': unsupported value", full));
      }
      order->push_back(full);
      (*values)[full] = std::move(items);
      (*info)[full] = {is_list, value_line};
    }
    return;
  }
  if (node.IsNull()) return;  // an empty file
  throw ConfigError(name, line, "a config file must be a map of 'key: value' lines");
}

bool ParseDouble(const std::string& s, double* out) {
  if (s.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE) return false;
  *out = v;
  return true;
}

}  // namespace

ConfigReader ConfigReader::FromFile(const std::filesystem::path& path) {
  return FromText(ReadTextFile(path), path);
}

ConfigReader ConfigReader::FromText(std::string_view text, const std::filesystem::path& name) {
  ConfigReader reader;
  reader.name_ = name;
  YAML::Node root;
  try {
    root = YAML::Load(std::string(text));
  } catch (const YAML::Exception& e) {
    throw ConfigError(name, e.mark.line + 1, fmt::format("not valid YAML: {}", e.msg));
  }
  std::vector<std::string> order;
  std::map<std::string, std::vector<std::string>> values;
  std::map<std::string, std::pair<bool, int>> info;
  try {
    Flatten(root, "", name, &order, &values, &info);
  } catch (const YAML::Exception& e) {
    throw ConfigError(name, e.mark.line + 1, fmt::format("not valid YAML: {}", e.msg));
  }
  for (const auto& key : order) {
    Entry entry;
    entry.values = values[key];
    entry.is_list = info[key].first;
    entry.line = info[key].second;
    reader.entries_[key] = std::move(entry);
  }
  return reader;
}

bool ConfigReader::Has(const std::string& key) const { return entries_.count(key) != 0; }

const ConfigReader::Entry* ConfigReader::Find(const std::string& key) {
  const auto it = entries_.find(key);
  if (it == entries_.end()) return nullptr;
  used_.insert(key);
  return &it->second;
}

const std::string& ConfigReader::Scalar(const std::string& key, const Entry& entry) const {
  if (entry.is_list || entry.values.size() != 1) Fail(key, "expected a single value, got a list");
  return entry.values.front();
}

void ConfigReader::Fail(const std::string& key, const std::string& message) const {
  const auto it = entries_.find(key);
  throw ConfigError(name_, it == entries_.end() ? 0 : it->second.line,
                    fmt::format("'{}': {}", key, message));
}

void ConfigReader::Read(const std::string& key, double* value) {
  const Entry* e = Find(key);
  if (e == nullptr) return;
  const std::string& s = Scalar(key, *e);
  double v = 0;
  if (!ParseDouble(s, &v)) Fail(key, fmt::format("expected a number, got '{}'", s));
  if (!std::isfinite(v)) Fail(key, fmt::format("expected a finite number, got '{}'", s));
  *value = v;
}

void ConfigReader::Read(const std::string& key, int64_t* value) {
  const Entry* e = Find(key);
  if (e == nullptr) return;
  const std::string& s = Scalar(key, *e);
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || end != s.c_str() + s.size() || errno == ERANGE) {
    Fail(key, fmt::format("expected an integer, got '{}'", s));
  }
  *value = v;
}

void ConfigReader::Read(const std::string& key, int* value) {
  int64_t v = *value;
  Read(key, &v);
  if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max()) {
    Fail(key, "integer out of range");
  }
  *value = static_cast<int>(v);
}

void ConfigReader::Read(const std::string& key, uint64_t* value) {
  int64_t v = static_cast<int64_t>(*value);
  Read(key, &v);
  if (v < 0) Fail(key, "expected a non-negative integer");
  *value = static_cast<uint64_t>(v);
}

void ConfigReader::Read(const std::string& key, bool* value) {
  const Entry* e = Find(key);
  if (e == nullptr) return;
  const std::string& s = Scalar(key, *e);
  if (s == "true" || s == "True" || s == "yes" || s == "on") {
    *value = true;
  } else if (s == "false" || s == "False" || s == "no" || s == "off") {
    *value = false;
  } else {
    Fail(key, fmt::format("expected true or false, got '{}'", s));
  }
}

void ConfigReader::Read(const std::string& key, std::string* value) {
  const Entry* e = Find(key);
  if (e == nullptr) return;
  *value = Scalar(key, *e);
}

void ConfigReader::Read(const std::string& key, std::vector<std::string>* value) {
  const Entry* e = Find(key);
  if (e == nullptr) return;
  *value = e->values;
}

void ConfigReader::Finish() const {
  const Entry* first = nullptr;
  std::string first_key;
  for (const auto& [key, entry] : entries_) {
    if (used_.count(key) != 0) continue;
    if (first == nullptr || entry.line < first->line) {
      first = &entry;
      first_key = key;
    }
  }
  if (first != nullptr) {
    throw ConfigError(name_, first->line, fmt::format("unknown key '{}'", first_key));
  }
}

namespace {
std::string Quote(const std::string& s) {
  YAML::Emitter out;
  out << s;
  return out.c_str();
}
}  // namespace

void ConfigWriter::Add(const std::string& key, double value) {
  items_.emplace_back(key, fmt::format("{}", value));
}
void ConfigWriter::Add(const std::string& key, int64_t value) {
  items_.emplace_back(key, fmt::format("{}", value));
}
void ConfigWriter::Add(const std::string& key, uint64_t value) {
  items_.emplace_back(key, fmt::format("{}", value));
}
void ConfigWriter::Add(const std::string& key, bool value) {
  items_.emplace_back(key, value ? "true" : "false");
}
void ConfigWriter::Add(const std::string& key, const std::string& value) {
  items_.emplace_back(key, Quote(value));
}
void ConfigWriter::Add(const std::string& key, const std::vector<std::string>& values) {
  std::string list = "[";
  for (size_t i = 0; i < values.size(); ++i) list += (i ? ", " : "") + Quote(values[i]);
  items_.emplace_back(key, list + "]");
}

std::string ConfigWriter::Yaml() const {
  std::ostringstream out;
  std::vector<std::string> open;  // the sections currently open
  for (const auto& [key, value] : items_) {
    std::vector<std::string> parts;
    size_t start = 0;
    for (size_t dot = key.find('.'); dot != std::string::npos; dot = key.find('.', start)) {
      parts.push_back(key.substr(start, dot - start));
      start = dot + 1;
    }
    const std::string leaf = key.substr(start);
    size_t common = 0;
    while (common < open.size() && common < parts.size() && open[common] == parts[common]) {
      ++common;
    }
    open.resize(common);
    for (size_t i = common; i < parts.size(); ++i) {
      out << std::string(2 * i, ' ') << parts[i] << ":\n";
      open.push_back(parts[i]);
    }
    out << std::string(2 * parts.size(), ' ') << leaf << ": " << value << "\n";
  }
  return out.str();
}

}  // namespace devo
