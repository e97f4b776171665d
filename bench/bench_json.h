#pragma once

// The last line of every bench: one JSON object with its figures.

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

namespace aurora::bench {

using Json = nlohmann::ordered_json;

// `v` to `decimals` places, so that the line stays readable (and as precise as the figure).
inline double Round(double v, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(v * scale) / scale;
}

inline void PrintJsonLine(const Json& j) { std::printf("%s\n", j.dump().c_str()); }

}  // namespace aurora::bench
