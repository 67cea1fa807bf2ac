#include "common/util/config.h"

#include <fstream>
#include <functional>
#include <sstream>

namespace meshsense {

struct Config::Shared {
  std::string file;
  YAML::Node root;
  std::set<std::string> read;  // full dotted paths that were read (and their parents)
};

Config::Config(std::shared_ptr<Shared> shared, YAML::Node node, std::string path)
    : shared_(std::move(shared)), node_(std::move(node)), path_(std::move(path)) {}

Config Config::Load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw ConfigError("config error: " + path + ": cannot open the file");
  std::stringstream text;
  text << in.rdbuf();
  return FromString(text.str(), path);
}

Config Config::FromString(const std::string& yaml, const std::string& name) {
  auto shared = std::make_shared<Shared>();
  shared->file = name;
  try {
    shared->root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw ConfigError("config error: " + name + ":" + std::to_string(e.mark.line + 1) + ":" +
                      std::to_string(e.mark.column + 1) + ": invalid YAML: " + e.msg);
  }
  if (shared->root.IsNull()) shared->root = YAML::Node(YAML::NodeType::Map);
  if (!shared->root.IsMap())
    throw ConfigError("config error: " + name + ": the top level must be a mapping of keys");
  YAML::Node root = shared->root;
  return Config(std::move(shared), root, "");
}

Config Config::Empty(const std::string& name) { return FromString("{}", name); }

const std::string& Config::file() const { return shared_->file; }

std::string Config::Full(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

void Config::Fail(const std::string& key, const std::string& what) const {
  throw ConfigError("config error: " + shared_->file + ": key '" + Full(key) + "' " + what);
}

std::optional<YAML::Node> Config::Find(const std::string& key) const {
  YAML::Node cur;
  cur.reset(node_);
  std::size_t start = 0;
  while (true) {
    std::size_t dot = key.find('.', start);
    std::string part =
        key.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
    if (!cur.IsMap()) return std::nullopt;
    YAML::Node next = cur[part];
    if (!next.IsDefined()) return std::nullopt;
    cur.reset(next);  // rebind; operator= would overwrite the node it refers to
    if (dot == std::string::npos) return cur;
    start = dot + 1;
  }
}

void Config::MarkRead(const std::string& key) const {
  std::string full = Full(key);
  shared_->read.insert(full);
  // Parents count as read so that an empty section is not reported.
  for (std::size_t dot = full.rfind('.'); dot != std::string::npos;
       dot = full.rfind('.', dot - 1)) {
    shared_->read.insert(full.substr(0, dot));
    if (dot == 0) break;
  }
}

bool Config::Has(const std::string& key) const {
  auto n = Find(key);
  return n && !n->IsNull();
}

std::string Config::GetChoice(const std::string& key, const std::string& fallback,
                              const std::vector<std::string>& choices) const {
  std::string v = Get<std::string>(key, fallback);
  for (const auto& c : choices)
    if (c == v) return v;
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  Fail(key, "must be one of {" + list + "}, got '" + v + "'");
}

Config Config::Section(const std::string& key) const {
  MarkRead(key);
  auto n = Find(key);
  if (!n || n->IsNull()) return Config(shared_, YAML::Node(YAML::NodeType::Map), Full(key));
  if (!n->IsMap()) Fail(key, "expected a mapping of keys");
  return Config(shared_, *n, Full(key));
}

std::vector<Config> Config::Sections(const std::string& key) const {
  MarkRead(key);
  std::vector<Config> out;
  auto n = Find(key);
  if (!n || n->IsNull()) return out;
  if (!n->IsSequence()) Fail(key, "expected a list of mappings");
  for (std::size_t i = 0; i < n->size(); ++i) {
    std::string item = key + "[" + std::to_string(i) + "]";
    if (!(*n)[i].IsMap()) Fail(item, "expected a mapping of keys");
    out.push_back(Config(shared_, (*n)[i], Full(item)));
    MarkRead(item);
  }
  return out;
}

namespace {
// A mapping key as a path component. Only scalar keys can ever be read; a list or mapping used as
// a key ("? [a, b]") gets a name that says so, so Finish() reports it as a ConfigError.
std::string KeyName(const YAML::Node& key) {
  if (!key.IsMap() && !key.IsSequence()) return key.as<std::string>();
  return std::string(key.IsMap() ? "<mapping" : "<list") + " as a key at line " +
         std::to_string(key.Mark().line + 1) + ">";
}

void FindUnread(const YAML::Node& node, const std::string& path, const std::set<std::string>& read,
                std::string* first) {
  if (!first->empty()) return;
  if (node.IsMap()) {
    for (const auto& kv : node) {
      std::string key = KeyName(kv.first);
      std::string full = path.empty() ? key : path + "." + key;
      if (!read.count(full)) {
        *first = full;
        return;
      }
      FindUnread(kv.second, full, read, first);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      std::string full = path + "[" + std::to_string(i) + "]";
      // Items of scalar lists are read as a whole; mapping items are tracked per key.
      if (node[i].IsMap() && read.count(full)) FindUnread(node[i], full, read, first);
    }
  }
}
}  // namespace

std::vector<std::string> Config::Keys() const {
  std::vector<std::string> keys;
  if (node_.IsMap())
    for (const auto& kv : node_) keys.push_back(KeyName(kv.first));
  return keys;
}

void Config::Skip(const std::string& key) const {
  MarkRead(key);
  auto n = Find(key);
  if (!n) return;
  std::function<void(const YAML::Node&, const std::string&)> mark = [&](const YAML::Node& node,
                                                                        const std::string& path) {
    shared_->read.insert(path);
    if (node.IsMap()) {
      for (const auto& kv : node) mark(kv.second, path + "." + KeyName(kv.first));
    } else if (node.IsSequence()) {
      for (std::size_t i = 0; i < node.size(); ++i)
        mark(node[i], path + "[" + std::to_string(i) + "]");
    }
  };
  mark(*n, Full(key));
}

void Config::Finish() const {
  std::string first;
  FindUnread(shared_->root, "", shared_->read, &first);
  if (!first.empty())
    throw ConfigError("config error: " + shared_->file + ": key '" + first +
                      "' is not a known setting (misspelt?)");
}

}  // namespace meshsense
