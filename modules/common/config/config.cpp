#include "common/config/config.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace quadpips::config {

struct Node::Impl {
  YAML::Node node;
  std::string file;
  std::string path;
  int line = 0;
};

namespace {

int line_of(const YAML::Node& n) { return n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }

std::string join_path(const std::string& parent, std::string_view key) {
  if (parent.empty()) return std::string(key);
  return parent + "." + std::string(key);
}

std::string scalar_text(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a sequence";
  if (n.IsMap()) return "a map";
  return "something else";
}

std::string fmt_num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

std::string one_of(std::initializer_list<std::string_view> options) {
  std::string s;
  for (auto o : options) {
    if (!s.empty()) s += ", ";
    s += std::string(o);
  }
  return s;
}

// yaml-cpp keeps the first of two equal keys in a map and drops the second without a word: a
// tunable set twice would silently keep the value the reader did not mean.
void reject_duplicate_keys(const YAML::Node& n, const std::string& file, const std::string& path) {
  if (n.IsMap()) {
    std::vector<std::pair<std::string, int>> seen;
    for (const auto& kv : n) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string();
      const std::string here = join_path(path, key);
      for (const auto& [k, line] : seen) {
        if (k == key) {
          throw ConfigError(file + ":" + std::to_string(line_of(kv.first)) + ": key '" + here + "': duplicate key (first at line " +
                            std::to_string(line) + ")");
        }
      }
      seen.emplace_back(key, line_of(kv.first));
      reject_duplicate_keys(kv.second, file, here);
    }
  } else if (n.IsSequence()) {
    for (std::size_t i = 0; i < n.size(); ++i) reject_duplicate_keys(n[i], file, path + "[" + std::to_string(i) + "]");
  }
}

}  // namespace

Node::Node(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Node::Node(const Node& o) : impl_(std::make_unique<Impl>(*o.impl_)) {}
Node& Node::operator=(const Node& o) {
  if (this != &o) impl_ = std::make_unique<Impl>(*o.impl_);
  return *this;
}
Node::~Node() = default;

Node Node::load_file(const std::string& path) {
  auto impl = std::make_unique<Impl>();
  impl->file = path;
  if (!std::filesystem::exists(path)) {
    throw ConfigError(path + ": cannot open file (does it exist?)");
  }
  if (std::filesystem::is_directory(path)) throw ConfigError(path + ": is a directory, expected a YAML file");
  try {
    impl->node = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw ConfigError(path + ": cannot read the file (permissions?)");
  } catch (const YAML::Exception& e) {
    throw ConfigError(path + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  reject_duplicate_keys(impl->node, path, "");
  if (!impl->node.IsMap()) {
    throw ConfigError(path + ":1: expected a YAML map at the top level, got " + scalar_text(impl->node));
  }
  impl->line = 1;
  return Node(std::move(impl));
}

Node Node::load_string(const std::string& text, const std::string& name) {
  auto impl = std::make_unique<Impl>();
  impl->file = name;
  try {
    impl->node = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    throw ConfigError(name + ":" + std::to_string(e.mark.line + 1) + ": YAML syntax error: " + e.msg);
  }
  reject_duplicate_keys(impl->node, name, "");
  impl->line = 1;
  return Node(std::move(impl));
}

void Node::fail(const std::string& what) const {
  std::string where = impl_->file + ":" + std::to_string(impl_->line) + ": ";
  if (!impl_->path.empty()) where += "key '" + impl_->path + "': ";
  throw ConfigError(where + what);
}

const std::string& Node::file() const { return impl_->file; }
int Node::line() const { return impl_->line; }
const std::string& Node::path() const { return impl_->path; }

bool Node::is_sequence() const { return impl_->node.IsSequence(); }
bool Node::is_map() const { return impl_->node.IsMap(); }

bool Node::has(std::string_view key) const {
  return impl_->node.IsMap() && impl_->node[std::string(key)].IsDefined();
}

std::optional<Node> Node::find(std::string_view key) const {
  if (!impl_->node.IsMap()) fail("expected a map, got " + scalar_text(impl_->node));
  YAML::Node child = impl_->node[std::string(key)];
  if (!child.IsDefined()) return std::nullopt;
  auto impl = std::make_unique<Impl>();
  impl->node = child;
  impl->file = impl_->file;
  impl->path = join_path(impl_->path, key);
  impl->line = line_of(child) > 0 ? line_of(child) : impl_->line;
  return Node(std::move(impl));
}

Node Node::at(std::string_view key) const {
  auto n = find(key);
  if (!n) {
    auto impl = std::make_unique<Impl>(*impl_);
    impl->path = join_path(impl_->path, key);
    Node(std::move(impl)).fail("missing required key");
  }
  return *n;
}

std::vector<std::string> Node::keys() const {
  std::vector<std::string> out;
  if (!impl_->node.IsMap()) return out;
  for (const auto& kv : impl_->node) out.push_back(kv.first.Scalar());
  return out;
}

void Node::expect_only(std::initializer_list<std::string_view> allowed) const {
  if (!impl_->node.IsMap()) fail("expected a map, got " + scalar_text(impl_->node));
  for (const auto& kv : impl_->node) {
    const std::string k = kv.first.Scalar();
    if (std::find(allowed.begin(), allowed.end(), std::string_view(k)) == allowed.end()) {
      auto impl = std::make_unique<Impl>(*impl_);
      impl->path = join_path(impl_->path, k);
      impl->line = line_of(kv.first);
      Node(std::move(impl)).fail("unknown key (expected one of: " + one_of(allowed) + ")");
    }
  }
}

double Node::as_double(double lo, double hi) const {
  const auto range = "[" + fmt_num(lo) + ", " + fmt_num(hi) + "]";
  if (!impl_->node.IsScalar()) fail("expected a number in " + range + ", got " + scalar_text(impl_->node));
  double v = 0.0;
  try {
    v = impl_->node.as<double>();
  } catch (const YAML::Exception&) {
    fail("expected a number in " + range + ", got " + scalar_text(impl_->node));
  }
  if (!std::isfinite(v) || v < lo || v > hi) {
    fail("expected a number in " + range + ", got " + scalar_text(impl_->node));
  }
  return v;
}

std::int64_t Node::as_int(std::int64_t lo, std::int64_t hi) const {
  const auto range = "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  if (!impl_->node.IsScalar()) fail("expected an integer in " + range + ", got " + scalar_text(impl_->node));
  std::int64_t v = 0;
  try {
    v = impl_->node.as<std::int64_t>();
  } catch (const YAML::Exception&) {
    fail("expected an integer in " + range + ", got " + scalar_text(impl_->node));
  }
  if (v < lo || v > hi) fail("expected an integer in " + range + ", got " + scalar_text(impl_->node));
  return v;
}

bool Node::as_bool() const {
  if (!impl_->node.IsScalar()) fail("expected true or false, got " + scalar_text(impl_->node));
  try {
    return impl_->node.as<bool>();
  } catch (const YAML::Exception&) {
    fail("expected true or false, got " + scalar_text(impl_->node));
  }
}

std::string Node::as_string() const {
  if (!impl_->node.IsScalar()) fail("expected a string, got " + scalar_text(impl_->node));
  return impl_->node.Scalar();
}

std::string Node::as_enum(std::initializer_list<std::string_view> options) const {
  const std::string s = impl_->node.IsScalar() ? impl_->node.Scalar() : std::string();
  if (!impl_->node.IsScalar() ||
      std::find(options.begin(), options.end(), std::string_view(s)) == options.end()) {
    fail("expected one of: " + one_of(options) + ", got " + scalar_text(impl_->node));
  }
  return s;
}

double Node::get_double(std::string_view key, double lo, double hi) const {
  return at(key).as_double(lo, hi);
}
double Node::get_double_or(std::string_view key, double fallback, double lo, double hi) const {
  auto n = find(key);
  return n ? n->as_double(lo, hi) : fallback;
}
std::int64_t Node::get_int(std::string_view key, std::int64_t lo, std::int64_t hi) const {
  return at(key).as_int(lo, hi);
}
std::int64_t Node::get_int_or(std::string_view key, std::int64_t fallback, std::int64_t lo,
                              std::int64_t hi) const {
  auto n = find(key);
  return n ? n->as_int(lo, hi) : fallback;
}
bool Node::get_bool(std::string_view key) const { return at(key).as_bool(); }
bool Node::get_bool_or(std::string_view key, bool fallback) const {
  auto n = find(key);
  return n ? n->as_bool() : fallback;
}
std::string Node::get_string(std::string_view key) const { return at(key).as_string(); }
std::string Node::get_string_or(std::string_view key, const std::string& fallback) const {
  auto n = find(key);
  return n ? n->as_string() : fallback;
}
std::string Node::get_enum(std::string_view key, std::initializer_list<std::string_view> options) const {
  return at(key).as_enum(options);
}
std::string Node::get_enum_or(std::string_view key, const std::string& fallback,
                              std::initializer_list<std::string_view> options) const {
  auto n = find(key);
  return n ? n->as_enum(options) : fallback;
}

std::size_t Node::size() const {
  if (!impl_->node.IsSequence()) fail("expected a sequence, got " + scalar_text(impl_->node));
  return impl_->node.size();
}

Node Node::operator[](std::size_t i) const {
  if (!impl_->node.IsSequence() || i >= impl_->node.size()) {
    fail("expected a sequence with an element " + std::to_string(i));
  }
  auto impl = std::make_unique<Impl>();
  impl->node = impl_->node[i];
  impl->file = impl_->file;
  impl->path = impl_->path + "[" + std::to_string(i) + "]";
  impl->line = line_of(impl->node) > 0 ? line_of(impl->node) : impl_->line;
  return Node(std::move(impl));
}

std::vector<double> Node::as_doubles(std::size_t n, double lo, double hi) const {
  const std::string want = n == 0 ? "a sequence of numbers" : "a sequence of " + std::to_string(n) + " numbers";
  if (!impl_->node.IsSequence()) fail("expected " + want + ", got " + scalar_text(impl_->node));
  if ((n != 0 && impl_->node.size() != n) || impl_->node.size() == 0) {
    fail("expected " + want + ", got " + std::to_string(impl_->node.size()));
  }
  std::vector<double> out;
  out.reserve(impl_->node.size());
  for (std::size_t i = 0; i < impl_->node.size(); ++i) out.push_back((*this)[i].as_double(lo, hi));
  return out;
}

std::vector<double> Node::get_doubles(std::string_view key, std::size_t n, double lo, double hi) const {
  return at(key).as_doubles(n, lo, hi);
}

std::vector<std::string> Node::get_strings(std::string_view key, std::size_t n) const {
  Node s = at(key);
  if (!s.is_sequence() || (n != 0 && s.size() != n)) {
    s.fail("expected a sequence of " + (n ? std::to_string(n) + " " : std::string()) + "strings");
  }
  std::vector<std::string> out;
  for (std::size_t i = 0; i < s.size(); ++i) out.push_back(s[i].as_string());
  return out;
}

std::string resolve_path(const Node& node, const std::string& relative) {
  std::filesystem::path p(relative);
  if (p.is_absolute()) return relative;
  return (std::filesystem::path(node.file()).parent_path() / p).lexically_normal().string();
}

}  // namespace quadpips::config
