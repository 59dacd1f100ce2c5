// Reading the JSON the CLI writes, for the tests that check it (nlohmann-json, tests only).
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace pm::test {

// The parsed file; throws std::runtime_error naming the file when it is missing or not JSON.
nlohmann::json read_json(const std::string& path);

}  // namespace pm::test
