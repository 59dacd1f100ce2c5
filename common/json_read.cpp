// Reading JSON: the one file that speaks nlohmann-json (STYLE.md habit 9); everything else uses
// pm::Json. Objects keep the file's member order (nlohmann's SAX-free DOM with ordered_json).
#include <cmath>

#include <nlohmann/json.hpp>

#include "common/error.h"
#include "common/file_io.h"
#include "common/json.h"

namespace pm {

namespace {

Json convert(const nlohmann::ordered_json& j) {
  switch (j.type()) {
    case nlohmann::ordered_json::value_t::null: return Json();
    case nlohmann::ordered_json::value_t::boolean: return Json(j.get<bool>());
    case nlohmann::ordered_json::value_t::number_integer: return Json(j.get<std::int64_t>());
    case nlohmann::ordered_json::value_t::number_unsigned: {
      const auto u = j.get<std::uint64_t>();
      if (u > static_cast<std::uint64_t>(INT64_MAX)) return Json(static_cast<double>(u));
      return Json(static_cast<std::int64_t>(u));
    }
    case nlohmann::ordered_json::value_t::number_float: return Json(j.get<double>());
    case nlohmann::ordered_json::value_t::string: return Json(j.get<std::string>());
    case nlohmann::ordered_json::value_t::array: {
      Json a = Json::array();
      for (const auto& item : j) a.push_back(convert(item));
      return a;
    }
    case nlohmann::ordered_json::value_t::object: {
      Json o = Json::object();
      for (const auto& [key, value] : j.items()) o[key] = convert(value);
      return o;
    }
    default: throw InputError("JSON: binary values are not supported");
  }
}

}  // namespace

Json Json::parse(const std::string& text, const std::string& source) {
  try {
    return convert(nlohmann::ordered_json::parse(text));
  } catch (const nlohmann::json::exception& e) {
    // e.what(): "[json.exception.parse_error.101] parse error at line 3, column 5: ..."
    std::string what = e.what();
    if (const auto p = what.find("] "); p != std::string::npos) what = what.substr(p + 2);
    throw FileError(source, "invalid JSON: " + what);
  } catch (const InputError& e) {
    throw FileError(source, e.what());
  }
}

Json Json::read(const std::string& path) {
  const Bytes bytes = read_file(path);
  return parse(std::string(bytes.begin(), bytes.end()), path);
}

}  // namespace pm
