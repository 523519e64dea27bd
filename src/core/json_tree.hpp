#pragma once
/// @file json_tree.hpp
/// JSON trees of untrusted size (a scene, a result file) built and freed so that running out of
/// memory stays an ordinary std::bad_alloc. Internal to softmanip and its applications.
///
/// nlohmann's destructor frees a tree through a heap-allocated stack: freeing a big tree
/// allocates, and a std::bad_alloc thrown there (a destructor is noexcept) ends the process with
/// std::terminate (SIGABRT) instead of the application's "out of memory" (status 4). That happens
/// exactly when memory is short: a tree half built when an allocation failed, or freed while an
/// error is reported. release_json frees any tree without allocating, and JsonTree / parse_json_tree
/// use it on every path, the error paths included.

#include <nlohmann/json.hpp>

#include <cstddef>
#include <iterator>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace softmanip::detail {

/// Frees every node of `root` (left null) without allocating and without recursion (a deeply
/// nested tree needs no stack either). It walks down the last children, keeping the way back in
/// the tree itself: the slot of the child being freed holds the chain of its ancestors, and every
/// move between slots only swaps pointers.
template <class Json>
void release_json(Json& root) noexcept {
  using array_t = typename Json::array_t;
  using object_t = typename Json::object_t;
  const auto last_child = [](Json& j) -> Json* {
    if (auto* a = j.template get_ptr<array_t*>()) return a->empty() ? nullptr : &a->back();
    if (auto* o = j.template get_ptr<object_t*>()) return o->empty() ? nullptr : &std::prev(o->end())->second;
    return nullptr;
  };
  const auto drop_last_child = [](Json& j) {
    if (auto* a = j.template get_ptr<array_t*>()) a->pop_back();
    else if (auto* o = j.template get_ptr<object_t*>()) o->erase(std::prev(o->end()));
  };
  Json chain;                // the parent of `node`, whose last slot holds its own parent, …; null at the top
  Json node(std::move(root)); // moves leave null behind
  for (;;) {
    if (Json* last = last_child(node)) {
      Json child(std::move(*last));
      *last = std::move(chain);
      chain = std::move(node);
      node = std::move(child);
      continue;
    }
    node = nullptr; // a leaf or an empty container: freed without allocating
    if (chain.is_null()) return;
    Json parent(std::move(chain));
    chain = std::move(*last_child(parent));
    drop_last_child(parent); // the slot of the child just freed
    node = std::move(parent);
  }
}

/// A JSON tree freed by release_json.
template <class Json>
struct JsonTree {
  JsonTree() = default;
  JsonTree(const JsonTree&) = delete;
  JsonTree& operator=(const JsonTree&) = delete;
  ~JsonTree() { release_json(value); }
  Json value;
};

/// What parse_json_tree reports about text that is not JSON.
struct JsonSyntaxError {
  bool failed = false;
  std::size_t byte = 0;    ///< where, counted from 1 (nlohmann's byte)
  int id = 0;              ///< nlohmann's exception id: 101 syntax, 406 a number beyond double range, …
  std::string message;     ///< nlohmann's message without its "[json.exception…] " prefix, token cut (json_excerpt)
  std::string path;        ///< JSON pointer of the value being read, its keys cut (json_excerpt)
  std::string duplicate;   ///< a repeated key (nlohmann would silently keep the last value), cut
};

/// `text` cut to at most about 80 bytes for a message: the first 64 bytes (not splitting a UTF-8
/// character), "…", and the total length ("… (10485760 bytes)"); unchanged when short.
inline std::string json_excerpt(std::string_view text) {
  constexpr std::size_t limit = 80, head = 64;
  if (text.size() <= limit) return std::string(text);
  std::size_t cut = head;
  while (cut > 0 && (static_cast<unsigned char>(text[cut]) & 0xC0) == 0x80) --cut; // a UTF-8 continuation byte
  return std::string(text.substr(0, cut)) + "… (" + std::to_string(text.size()) + " bytes)";
}

/// Escapes a key for use in a JSON pointer (RFC 6901: '~' → "~0", '/' → "~1").
inline std::string json_pointer_key(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~') out += "~0";
    else if (c == '/') out += "~1";
    else out += c;
  }
  return out;
}

namespace json_tree_impl {

/// nlohmann SAX events building the tree, following the JSON pointer of the value being read.
template <class Json>
class Builder {
public:
  using string_t = typename Json::string_t;
  Builder(Json& root, JsonSyntaxError& error) : root_(root), error_(error) {}

  bool null() { return put(Json(nullptr)); }
  bool boolean(bool v) { return put(Json(v)); }
  bool number_integer(typename Json::number_integer_t v) { return put(Json(v)); }
  bool number_unsigned(typename Json::number_unsigned_t v) { return put(Json(v)); }
  bool number_float(typename Json::number_float_t v, const string_t&) { return put(Json(v)); }
  bool string(string_t& v) { return put(Json(std::move(v))); }
  bool binary(typename Json::binary_t& v) { return put(Json::binary(std::move(v))); }
  bool start_object(std::size_t) { return open(Json(nlohmann::detail::value_t::object)); }
  bool start_array(std::size_t) { return open(Json(nlohmann::detail::value_t::array)); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }
  bool key(string_t& k) {
    Frame& f = frames_.back();
    const auto* object = f.node->template get_ptr<const typename Json::object_t*>();
    if (object->find(k) != object->end()) {
      error_.failed = true;
      error_.path = path_of(frames_.size() - 1);
      error_.path += '/';
      error_.path += json_excerpt(json_pointer_key(k));
      error_.duplicate = json_excerpt(k);
      return false;
    }
    f.key = std::move(k);
    return true;
  }
  bool parse_error(std::size_t position, const std::string& last_token, const nlohmann::detail::exception& e) {
    std::string message = e.what();
    const auto close = message.find("] ");
    if (message.rfind("[json.exception", 0) == 0 && close != std::string::npos) message.erase(0, close + 2);
    if (last_token.size() > 80) // "last read: '<token>'", "number overflow parsing '<token>'"
      if (const auto at = message.rfind(last_token); at != std::string::npos)
        message.replace(at, last_token.size(), json_excerpt(last_token));
    error_.failed = true;
    error_.byte = position;
    error_.id = e.id;
    error_.message = json_excerpt_long(message);
    error_.path = current_path();
    return false;
  }

  /// JSON pointer of the value being read.
  std::string current_path() const { return frames_.empty() ? std::string() : path_of(frames_.size()); }

private:
  struct Frame {
    Json* node;
    string_t key; // objects: the key of the member being read
  };
  /// A whole message kept to a few hundred bytes, whatever else nlohmann put in it.
  static std::string json_excerpt_long(const std::string& message) {
    return message.size() <= 240 ? message : message.substr(0, 200) + "… (" + std::to_string(message.size()) + " bytes)";
  }
  std::string path_of(std::size_t depth) const {
    std::string path;
    for (std::size_t k = 0; k < depth; ++k) {
      const Frame& f = frames_[k];
      path += '/'; // appended: GCC 12 flags "/" + std::string (an insert) with a false -Wrestrict
      // An array's element being read is its next one, unless it is a container already in it.
      if (const auto* a = f.node->template get_ptr<const typename Json::array_t*>())
        path += std::to_string(a->size() - (k + 1 < frames_.size() ? 1 : 0));
      else
        path += json_excerpt(json_pointer_key(f.key));
    }
    return path;
  }
  Json* put(Json&& v) {
    if (frames_.empty()) {
      root_ = std::move(v);
      return &root_;
    }
    Frame& f = frames_.back();
    if (auto* a = f.node->template get_ptr<typename Json::array_t*>()) {
      a->push_back(std::move(v));
      return &a->back();
    }
    auto* o = f.node->template get_ptr<typename Json::object_t*>();
    return &o->emplace(f.key, std::move(v)).first->second; // the key stays: it is on the path of what follows
  }
  bool open(Json&& v) {
    Json* node = put(std::move(v));
    frames_.push_back({node, {}});
    return true;
  }
  bool close() {
    frames_.pop_back();
    return true;
  }
  Json& root_;
  JsonSyntaxError& error_;
  std::vector<Frame> frames_;
};

} // namespace json_tree_impl

/// Parses `text` (one JSON value, nothing after it) into `tree`; false with `error` set when it is
/// not JSON or repeats a key. Out of memory throws std::bad_alloc with the partial tree already
/// freed (release_json), so the caller's handler runs instead of std::terminate.
template <class Json>
bool parse_json_tree(const std::string& text, JsonTree<Json>& tree, JsonSyntaxError& error) {
  error = JsonSyntaxError{};
  json_tree_impl::Builder<Json> builder(tree.value, error);
  bool ok = false;
  try {
    ok = Json::sax_parse(text, &builder);
  } catch (...) {
    release_json(tree.value);
    throw;
  }
  if (!ok) {
    release_json(tree.value);
    error.failed = true;
  }
  return ok;
}

} // namespace softmanip::detail
