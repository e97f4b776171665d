#include "common/bus/fault_injection.h"

#include <cstdlib>
#include <functional>
#include <sstream>
#include <stdexcept>

namespace aurora::bus {

FaultSpec ParseFaultSpec(const std::string& text) {
  FaultSpec spec;
  std::stringstream items(text);
  std::string item;
  while (std::getline(items, item, ',')) {
    if (item.empty()) continue;
    const size_t eq = item.find('=');
    const std::string key = item.substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : item.substr(eq + 1);
    char* end = nullptr;
    const double v = std::strtod(value.c_str(), &end);
    if (value.empty() || end != value.c_str() + value.size()) {
      throw std::invalid_argument("fault spec '" + text + "': '" + item + "' is not NAME=NUMBER");
    }
    if (key == "seed") {
      spec.seed = static_cast<uint64_t>(v);
      continue;
    }
    if (!(v >= 0 && v <= 1)) {
      throw std::invalid_argument("fault spec '" + text + "': " + key +
                                  " must be a probability in [0, 1]");
    }
    if (key == "drop") {
      spec.drop = v;
    } else if (key == "duplicate") {
      spec.duplicate = v;
    } else if (key == "reorder") {
      spec.reorder = v;
    } else {
      throw std::invalid_argument("fault spec '" + text + "': unknown fault '" + key +
                                  "' (known: drop, duplicate, reorder, seed)");
    }
  }
  return spec;
}

FaultSpec FaultSpecFromEnvironment() {
  const char* text = std::getenv("AURORA_FAULTS");
  if (text == nullptr) return {};
  try {
    return ParseFaultSpec(text);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string("AURORA_FAULTS: ") + e.what());
  }
}

FaultInjector::FaultInjector(const FaultSpec& spec, const std::string& salt)
    : spec_(spec), salt_(salt) {}

std::vector<FaultInjector::Message> FaultInjector::Apply(const std::string& channel,
                                                         const void* data, int size) {
  std::uniform_real_distribution<double> u(0, 1);
  auto it = rng_by_channel_.find(channel);
  if (it == rng_by_channel_.end()) {
    const uint64_t stream = spec_.seed ^ std::hash<std::string>()(salt_ + "\n" + channel);
    it = rng_by_channel_.emplace(channel, std::mt19937_64(stream)).first;
  }
  std::mt19937_64& rng = it->second;
  const auto* b = static_cast<const uint8_t*>(data);
  Message msg{channel, std::vector<uint8_t>(b, b + size)};
  std::vector<Message> out;
  if (u(rng) < spec_.drop) {
    ++dropped_;
    return out;  // a held message waits for the next publication
  }
  if (u(rng) < spec_.reorder && held_.empty()) {
    ++reordered_;
    held_.push_back(std::move(msg));
    return out;
  }
  const bool twice = u(rng) < spec_.duplicate;
  out.push_back(msg);
  if (twice) {
    ++duplicated_;
    out.push_back(msg);
  }
  for (Message& h : held_) out.push_back(std::move(h));
  held_.clear();
  return out;
}

}  // namespace aurora::bus
