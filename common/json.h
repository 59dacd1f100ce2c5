// A small JSON value for machine-readable summaries (--json) and manifests, written here and read
// through nlohmann-json (common/json_read.cpp, the one file that speaks it).
//
//   Json j = Json::object();
//   j["volume_ml"] = 73.2;  j["closed"] = true;  j["labels"] = Json::array({1, 2});
//   write_file_atomic(path, j.dump(2));
//
//   const Json m = Json::read("cohort.json");           // FileError naming the file when malformed
//   for (const Json& c : m.at("cases").elements()) c.at("id").as_string();
//
// Objects keep insertion order (also when read), so the same run gives the same bytes. Numbers
// are written with the shortest representation that reads back to the same double; NaN/Inf
// become null. Reading accessors throw InputError ("expected a string, got a number", "missing
// key 'id'"); callers that know the file rethrow it as a FileError naming it.
#pragma once

#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace pm {

class Json {
public:
  using Array = std::vector<Json>;
  using Object = std::vector<std::pair<std::string, Json>>;

  Json() : value_(nullptr) {}
  Json(std::nullptr_t) : value_(nullptr) {}
  Json(bool b) : value_(b) {}
  Json(int v) : value_(static_cast<std::int64_t>(v)) {}
  Json(long v) : value_(static_cast<std::int64_t>(v)) {}
  Json(long long v) : value_(static_cast<std::int64_t>(v)) {}
  Json(unsigned v) : value_(static_cast<std::int64_t>(v)) {}
  Json(unsigned long v) : value_(static_cast<std::int64_t>(v)) {}
  Json(unsigned long long v) : value_(static_cast<std::int64_t>(v)) {}
  Json(double v) : value_(v) {}
  Json(float v) : value_(static_cast<double>(v)) {}
  Json(const char* s) : value_(std::string(s)) {}
  Json(std::string s) : value_(std::move(s)) {}

  static Json object() { Json j; j.value_ = Object{}; return j; }
  static Json array(std::initializer_list<Json> items = {}) { Json j; j.value_ = Array(items); return j; }
  template <class Range>
  static Json array_of(const Range& items) {
    Json j = array();
    for (const auto& x : items) j.push_back(Json(x));
    return j;
  }

  // Object access: inserts a null member if the key is new (the value becomes an object).
  Json& operator[](const std::string& key);
  void push_back(Json item);  // the value becomes an array if it was null

  bool is_object() const { return std::holds_alternative<Object>(value_); }
  bool is_array() const { return std::holds_alternative<Array>(value_); }
  bool is_null() const { return std::holds_alternative<std::nullptr_t>(value_); }
  bool is_string() const { return std::holds_alternative<std::string>(value_); }
  bool is_number() const { return std::holds_alternative<std::int64_t>(value_) || std::holds_alternative<double>(value_); }
  bool is_bool() const { return std::holds_alternative<bool>(value_); }

  // Reading. `source` names the text in errors (a file path).
  static Json parse(const std::string& text, const std::string& source);
  static Json read(const std::string& path);  // read_file + parse; FileError naming the path
  const Json* find(const std::string& key) const;  // nullptr when absent or not an object
  const Json& at(const std::string& key) const;    // InputError when absent
  const Object& items() const;                     // InputError unless an object
  const Array& elements() const;                   // InputError unless an array
  const std::string& as_string() const;
  double as_number() const;
  std::int64_t as_int() const;  // an integer, or a double with an integral value
  bool as_bool() const;

  // indent < 0: one line; otherwise pretty-printed with that many spaces. Ends without newline.
  std::string dump(int indent = -1) const;

private:
  const char* kind() const;
  void dump_to(std::string& out, int indent, int depth) const;
  std::variant<std::nullptr_t, bool, std::int64_t, double, std::string, Array, Object> value_;
};

// Escapes a string for inclusion in JSON (with the quotes).
std::string json_quote(const std::string& s);

}  // namespace pm
