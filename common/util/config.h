#pragma once
/// YAML configuration with validation: typed reads that name the file and the key on error, and a
/// final check that rejects keys nobody read (typos), so a bad config fails at start-up in one
/// line.

#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace meshsense {

/// A configuration problem; what() is one line naming the file, the key and what is wrong.
class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A view of one mapping in a YAML file. Keys are dotted paths relative to the view
/// ("dds.domain_id"). Views share one record of the keys read, checked by Finish().
class Config {
 public:
  /// Parses FILE; throws ConfigError on a missing file or invalid YAML (with the line).
  static Config Load(const std::string& path);
  /// Parses YAML text; `name` stands for the file in messages.
  static Config FromString(const std::string& yaml, const std::string& name = "<inline>");
  /// An empty configuration (every Get returns its fallback).
  static Config Empty(const std::string& name = "<defaults>");

  bool Has(const std::string& key) const;
  /// The keys of this mapping, in file order (reads nothing).
  std::vector<std::string> Keys() const;
  /// The value at key, or fallback when absent. Throws ConfigError when present but of the wrong
  /// type.
  template <class T>
  T Get(const std::string& key, const T& fallback) const;
  /// The value at key; throws ConfigError when absent or of the wrong type.
  template <class T>
  T Require(const std::string& key) const;
  /// Like Get, and throws unless lo <= value <= hi.
  template <class T>
  T GetInRange(const std::string& key, const T& fallback, const T& lo, const T& hi) const;
  /// A list of scalars (absent: fallback).
  template <class T>
  std::vector<T> GetList(const std::string& key, const std::vector<T>& fallback) const;
  /// One of `choices` (absent: fallback).
  std::string GetChoice(const std::string& key, const std::string& fallback,
                        const std::vector<std::string>& choices) const;

  /// The mapping at key (an empty view when absent). Throws when present but not a mapping.
  Config Section(const std::string& key) const;
  /// The list of mappings at key (empty when absent).
  std::vector<Config> Sections(const std::string& key) const;

  /// Marks key and everything below it as read (a section another program validates).
  void Skip(const std::string& key) const;
  /// Throws ConfigError naming the first key that was never read.
  void Finish() const;
  /// Throws ConfigError for `key` with `what` (for checks across keys).
  [[noreturn]] void Fail(const std::string& key, const std::string& what) const;

  const std::string& file() const;
  /// The dotted path of this view inside the file ("" for the root).
  const std::string& path() const { return path_; }

 private:
  struct Shared;
  Config(std::shared_ptr<Shared> shared, YAML::Node node, std::string path);
  std::optional<YAML::Node> Find(const std::string& key) const;
  std::string Full(const std::string& key) const;
  void MarkRead(const std::string& key) const;
  template <class T>
  T Convert(const YAML::Node& node, const std::string& key) const;
  static std::string TypeName(const char* type_id);

  std::shared_ptr<Shared> shared_;
  YAML::Node node_;
  std::string path_;
};

}  // namespace meshsense

#include "common/util/config_inl.h"
