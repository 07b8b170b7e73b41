#pragma once
// Integers read from JSON files without nlohmann's silent conversions: get<int> wraps 4294967297
// to 1 and cuts 2.5 to 2, and get<std::uint64_t> reads -1 as 2^64 - 1.
#include <algorithm>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>

namespace cmg {

/// True iff `v` is an integer number >= 0 (any that std::uint64_t holds).
inline bool is_non_negative_integer(const nlohmann::json& v) {
  return v.is_number_unsigned() || (v.is_number_integer() && v.get<std::int64_t>() >= 0);
}

/// `v` when it is an integer number in [lo, hi]; nothing otherwise.
inline std::optional<std::int64_t> integer_in(const nlohmann::json& v, std::int64_t lo,
                                              std::int64_t hi) {
  if (!v.is_number_integer()) return std::nullopt;
  // Above 2^63 an unsigned value would read as negative: saturate it instead.
  const std::int64_t x =
      v.is_number_unsigned()
          ? static_cast<std::int64_t>(std::min<std::uint64_t>(v.get<std::uint64_t>(), INT64_MAX))
          : v.get<std::int64_t>();
  if (x < lo || x > hi) return std::nullopt;
  return x;
}

}  // namespace cmg
