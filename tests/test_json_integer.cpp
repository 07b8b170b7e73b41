// Integers from JSON files: no wrapping, truncation or sign flips (models/json_integer.h).
#include <gtest/gtest.h>

#include "models/json_integer.h"

namespace cmg {
namespace {

using nlohmann::json;

TEST(JsonInteger, RangeIsExactAndNothingIsConverted) {
  EXPECT_EQ(integer_in(json(5), 1, 10), 5);
  EXPECT_EQ(integer_in(json(1), 1, 10), 1);
  EXPECT_EQ(integer_in(json(10), 1, 10), 10);
  EXPECT_FALSE(integer_in(json(0), 1, 10));
  EXPECT_FALSE(integer_in(json(11), 1, 10));
  EXPECT_FALSE(integer_in(json(std::int64_t{4294967297}), 1, 1024));  // get<int> gives 1
  EXPECT_FALSE(integer_in(json(std::uint64_t{18446744073709551615u}), -1, 1024));  // not -1
  EXPECT_FALSE(integer_in(json(2.5), 1, 10));  // get<int> gives 2
  EXPECT_FALSE(integer_in(json(2.0), 1, 10));  // a float, even a whole one
  EXPECT_FALSE(integer_in(json("3"), 1, 10));
  EXPECT_EQ(integer_in(json(-3), -5, 5), -3);
  EXPECT_TRUE(is_non_negative_integer(json(0)));
  EXPECT_TRUE(is_non_negative_integer(json(std::uint64_t{18446744073709551615u})));
  EXPECT_FALSE(is_non_negative_integer(json(-1)));  // get<uint64_t> gives 2^64 - 1
  EXPECT_FALSE(is_non_negative_integer(json(1.5)));
}

}  // namespace
}  // namespace cmg
