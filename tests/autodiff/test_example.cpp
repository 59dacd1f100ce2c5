// Docs that can run, run (STYLE.md habit 11): the example trains and its loss falls.
#include <doctest/doctest.h>

#include <cstdio>
#include <string>

TEST_CASE("examples/mlp_regression trains an MLP with the engine alone") {
  std::FILE* pipe = popen(PELVIMESH_EXAMPLE_MLP " 2000", "r");
  REQUIRE(pipe != nullptr);
  std::string output;
  char buffer[256];
  while (std::fgets(buffer, sizeof buffer, pipe)) output += buffer;
  const int status = pclose(pipe);
  CHECK(status == 0);
  double first = -1, final_mse = -1;
  std::sscanf(output.c_str(), "step %*d mse %lf", &first);
  const auto at = output.find("final_mse ");
  REQUIRE(at != std::string::npos);
  final_mse = std::stod(output.substr(at + 10));
  INFO(output);
  CHECK(first > 0.1);       // the untrained network is far off
  CHECK(final_mse < 5e-3);  // and the trained one fits the curve
}
