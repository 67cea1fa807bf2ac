#pragma once
// Template bodies of Config (included by config.h).

#include <cctype>
#include <sstream>
#include <type_traits>

namespace meshsense {

namespace config_detail {
template <class T>
constexpr const char* Expected() {
  if constexpr (std::is_same_v<T, bool>)
    return "a boolean (true/false)";
  else if constexpr (std::is_integral_v<T> && std::is_unsigned_v<T>)
    return "a non-negative integer";
  else if constexpr (std::is_integral_v<T>)
    return "an integer";
  else if constexpr (std::is_floating_point_v<T>)
    return "a number";
  else
    return "a string";
}
}  // namespace config_detail

template <class T>
T Config::Convert(const YAML::Node& node, const std::string& key) const {
  if (!node.IsScalar())
    Fail(key, std::string("expected ") + config_detail::Expected<T>() + ", got a " +
                  (node.IsSequence() ? "list"
                   : node.IsMap()    ? "mapping"
                                     : "null"));
  const std::string text = node.Scalar();
  if constexpr (std::is_integral_v<T> && !std::is_same_v<T, bool>) {
    // yaml-cpp accepts "1.5" for int by truncation in some versions; be strict.
    for (char c : text)
      if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '-' || c == '+'))
        Fail(key, std::string("expected ") + config_detail::Expected<T>() + ", got '" + text + "'");
    if constexpr (std::is_unsigned_v<T>)
      if (!text.empty() && text[0] == '-')
        Fail(key, std::string("expected ") + config_detail::Expected<T>() + ", got '" + text + "'");
  }
  T value{};
  if (!YAML::convert<T>::decode(node, value))
    Fail(key, std::string("expected ") + config_detail::Expected<T>() + ", got '" + text + "'");
  if constexpr (std::is_floating_point_v<T>) {
    if (!(value == value) || value > 1e300 || value < -1e300)
      Fail(key, "must be a finite number, got '" + text + "'");
  }
  return value;
}

template <class T>
T Config::Get(const std::string& key, const T& fallback) const {
  MarkRead(key);
  auto node = Find(key);
  if (!node || node->IsNull()) return fallback;
  return Convert<T>(*node, key);
}

template <class T>
T Config::Require(const std::string& key) const {
  MarkRead(key);
  auto node = Find(key);
  if (!node || node->IsNull()) Fail(key, "is required but missing");
  return Convert<T>(*node, key);
}

template <class T>
T Config::GetInRange(const std::string& key, const T& fallback, const T& lo, const T& hi) const {
  T v = Get<T>(key, fallback);
  if (v < lo || v > hi) {
    std::ostringstream os;
    os << "must be in [" << lo << ", " << hi << "], got " << v;
    Fail(key, os.str());
  }
  return v;
}

template <class T>
std::vector<T> Config::GetList(const std::string& key, const std::vector<T>& fallback) const {
  MarkRead(key);
  auto node = Find(key);
  if (!node || node->IsNull()) return fallback;
  if (!node->IsSequence())
    Fail(key, std::string("expected a list of ") + config_detail::Expected<T>());
  std::vector<T> out;
  for (std::size_t i = 0; i < node->size(); ++i)
    out.push_back(Convert<T>((*node)[i], key + "[" + std::to_string(i) + "]"));
  return out;
}

}  // namespace meshsense
