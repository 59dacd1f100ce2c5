#include "common/json.h"

#include <charconv>
#include <cmath>

#include "common/error.h"

namespace pm {

Json& Json::operator[](const std::string& key) {
  if (std::holds_alternative<std::nullptr_t>(value_)) value_ = Object{};
  if (!is_object()) throw InternalError("Json: operator[] on a non-object");
  auto& obj = std::get<Object>(value_);
  for (auto& [k, v] : obj)
    if (k == key) return v;
  obj.emplace_back(key, Json());
  return obj.back().second;
}

void Json::push_back(Json item) {
  if (std::holds_alternative<std::nullptr_t>(value_)) value_ = Array{};
  if (!is_array()) throw InternalError("Json: push_back on a non-array");
  std::get<Array>(value_).push_back(std::move(item));
}

const char* Json::kind() const {
  switch (value_.index()) {
    case 0: return "null";
    case 1: return "a boolean";
    case 2: case 3: return "a number";
    case 4: return "a string";
    case 5: return "an array";
    default: return "an object";
  }
}

const Json* Json::find(const std::string& key) const {
  if (!is_object()) return nullptr;
  for (const auto& [k, v] : std::get<Object>(value_))
    if (k == key) return &v;
  return nullptr;
}

const Json& Json::at(const std::string& key) const {
  if (!is_object()) throw InputError(std::string("JSON: expected an object with key '") + key + "', got " + kind());
  if (const Json* v = find(key)) return *v;
  throw InputError("JSON: missing key '" + key + "'");
}

const Json::Object& Json::items() const {
  if (!is_object()) throw InputError(std::string("JSON: expected an object, got ") + kind());
  return std::get<Object>(value_);
}

const Json::Array& Json::elements() const {
  if (!is_array()) throw InputError(std::string("JSON: expected an array, got ") + kind());
  return std::get<Array>(value_);
}

const std::string& Json::as_string() const {
  if (!is_string()) throw InputError(std::string("JSON: expected a string, got ") + kind());
  return std::get<std::string>(value_);
}

double Json::as_number() const {
  if (const auto* i = std::get_if<std::int64_t>(&value_)) return static_cast<double>(*i);
  if (const auto* d = std::get_if<double>(&value_)) return *d;
  throw InputError(std::string("JSON: expected a number, got ") + kind());
}

std::int64_t Json::as_int() const {
  if (const auto* i = std::get_if<std::int64_t>(&value_)) return *i;
  if (const auto* d = std::get_if<double>(&value_); d && std::isfinite(*d) && std::floor(*d) == *d &&
                                                     std::abs(*d) < 9.007199254740992e15)
    return static_cast<std::int64_t>(*d);
  throw InputError(std::string("JSON: expected an integer, got ") + (is_number() ? "a fraction" : kind()));
}

bool Json::as_bool() const {
  if (!is_bool()) throw InputError(std::string("JSON: expected a boolean, got ") + kind());
  return std::get<bool>(value_);
}

std::string json_quote(const std::string& s) {
  std::string out = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20) {
          const char hex[] = "0123456789abcdef";
          out += "\\u00";
          out += hex[c >> 4];
          out += hex[c & 15];
        } else {
          out += static_cast<char>(c);
        }
    }
  }
  out += '"';
  return out;
}

std::string Json::dump(int indent) const {
  std::string out;
  dump_to(out, indent, 0);
  return out;
}

void Json::dump_to(std::string& out, int indent, int depth) const {
  auto newline = [&](int d) {
    if (indent < 0) return;
    out += '\n';
    out.append(static_cast<std::size_t>(indent * d), ' ');
  };
  if (std::holds_alternative<std::nullptr_t>(value_)) {
    out += "null";
  } else if (const bool* b = std::get_if<bool>(&value_)) {
    out += *b ? "true" : "false";
  } else if (const std::int64_t* i = std::get_if<std::int64_t>(&value_)) {
    out += std::to_string(*i);
  } else if (const double* d = std::get_if<double>(&value_)) {
    if (!std::isfinite(*d)) {
      out += "null";
    } else if (*d == 0.0 && std::signbit(*d)) {
      out += "-0.0";  // "-0" would read back as the integer 0 (found by fuzzing)
    } else {
      char buffer[64];
      auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, *d);
      out.append(buffer, end);
    }
  } else if (const std::string* s = std::get_if<std::string>(&value_)) {
    out += json_quote(*s);
  } else if (const Array* a = std::get_if<Array>(&value_)) {
    out += '[';
    for (std::size_t k = 0; k < a->size(); ++k) {
      if (k) out += indent < 0 ? ", " : ",";
      newline(depth + 1);
      (*a)[k].dump_to(out, indent, depth + 1);
    }
    if (!a->empty()) newline(depth);
    out += ']';
  } else {
    const Object& o = std::get<Object>(value_);
    out += '{';
    for (std::size_t k = 0; k < o.size(); ++k) {
      if (k) out += indent < 0 ? ", " : ",";
      newline(depth + 1);
      out += json_quote(o[k].first);
      out += ": ";
      o[k].second.dump_to(out, indent, depth + 1);
    }
    if (!o.empty()) newline(depth);
    out += '}';
  }
}

}  // namespace pm
