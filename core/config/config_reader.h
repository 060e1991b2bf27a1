// The one YAML loader of devo. A config file is a (possibly nested) map of scalars and lists
// of scalars; keys are addressed with dots ("refine.window"). Every Read* marks its key as
// used; Finish() rejects any key nobody asked for, naming the file and line, so a misspelt
// key never passes silently. Values that do not parse, or are not finite, are ConfigErrors
// with the line.
#pragma once

#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <vector>

namespace devo {

class ConfigReader {
 public:
  /// An empty config (every Read* keeps its default).
  ConfigReader() = default;
  /// Throws IoError when unreadable, ConfigError (with line) when not a map of scalars.
  static ConfigReader FromFile(const std::filesystem::path& path);
  /// As FromFile, from text; `name` is used in messages.
  static ConfigReader FromText(std::string_view text, const std::filesystem::path& name);

  bool Has(const std::string& key) const;
  /// Each leaves `value` unchanged when the key is absent; throws ConfigError when present
  /// but malformed (not a number, not finite, not an integer, not true/false).
  void Read(const std::string& key, double* value);
  void Read(const std::string& key, int* value);
  void Read(const std::string& key, int64_t* value);
  void Read(const std::string& key, uint64_t* value);
  void Read(const std::string& key, bool* value);
  void Read(const std::string& key, std::string* value);
  void Read(const std::string& key, std::vector<std::string>* value);
  /// A ConfigError at `key`'s line (for range checks done by the caller).
  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;

  /// Throws ConfigError naming the first key (in file order) that was never read.
  void Finish() const;

  const std::filesystem::path& name() const { return name_; }

 private:
  struct Entry {
    std::vector<std::string> values;  ///< one for a scalar, any number for a list
    bool is_list = false;
    int line = 0;  ///< 1-based
  };
  const Entry* Find(const std::string& key);
  const std::string& Scalar(const std::string& key, const Entry& entry) const;

  std::filesystem::path name_;
  std::map<std::string, Entry> entries_;
  std::set<std::string> used_;
};

/// Writes a config back as YAML (nested maps from dotted keys, in the order added), for the
/// `config.yaml` every output folder gets.
class ConfigWriter {
 public:
  void Add(const std::string& key, double value);
  void Add(const std::string& key, int64_t value);
  void Add(const std::string& key, int value) { Add(key, static_cast<int64_t>(value)); }
  void Add(const std::string& key, uint64_t value);
  void Add(const std::string& key, bool value);
  void Add(const std::string& key, const std::string& value);
  void Add(const std::string& key, const char* value) { Add(key, std::string(value)); }
  void Add(const std::string& key, const std::vector<std::string>& values);
  std::string Yaml() const;

 private:
  std::vector<std::pair<std::string, std::string>> items_;  ///< key, YAML scalar or [list]
};

}  // namespace devo
