// The PLY reader (models/ply_reader.h): one cube written as ASCII, binary little- and big-endian,
// with properties and elements the reader must skip and a quad it must split, reads back to the
// same vertices and triangles; each malformed body or header is an InputError naming the cause.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "models/error.h"
#include "models/ply_reader.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

// A unit cube: 8 corners, 5 faces as 10 triangles and the top as one quad.
const double kCorners[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                               {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
const std::vector<std::vector<int>> kFaces = {{0, 2, 1}, {0, 3, 2}, {0, 1, 5},   {0, 5, 4},
                                              {1, 2, 6}, {1, 6, 5}, {2, 3, 7},   {2, 7, 6},
                                              {3, 0, 4}, {3, 4, 7}, {4, 5, 6, 7}};

std::string header(const std::string& format) {
  return "ply\nformat " + format +
         " 1.0\ncomment written by the test\nelement vertex 8\nproperty float nx\n"
         "property double x\nproperty double y\nproperty double z\nproperty uchar red\n"
         "element face 11\nproperty uchar flags\nproperty list uchar int vertex_indices\n"
         "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n";
}

template <class T>
void put(std::string& out, T value, bool big) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &value, sizeof(T));
  if (big != (std::endian::native == std::endian::big)) std::reverse(b, b + sizeof(T));
  out.append(reinterpret_cast<const char*>(b), sizeof(T));
}

std::string binary_cube(bool big) {
  std::string s = header(big ? "binary_big_endian" : "binary_little_endian");
  for (const auto& c : kCorners) {
    put<float>(s, 0.5f, big);
    for (double v : c) put<double>(s, v, big);
    put<std::uint8_t>(s, 200, big);
  }
  for (const auto& f : kFaces) {
    put<std::uint8_t>(s, 7, big);
    put<std::uint8_t>(s, static_cast<std::uint8_t>(f.size()), big);
    for (int i : f) put<std::int32_t>(s, i, big);
  }
  put<std::int32_t>(s, 0, big);
  put<std::int32_t>(s, 1, big);
  return s;
}

std::string ascii_cube() {
  std::ostringstream s;
  s << header("ascii");
  for (const auto& c : kCorners) s << "0.5 " << c[0] << ' ' << c[1] << ' ' << c[2] << " 200\n";
  for (const auto& f : kFaces) {
    s << "7 " << f.size();
    for (int i : f) s << ' ' << i;
    s << '\n';
  }
  s << "0 1\n";
  return s.str();
}

void expect_cube(const Mesh& m) {
  ASSERT_EQ(m.vertices.size(), 8u);
  for (int v = 0; v < 8; ++v)
    EXPECT_EQ(m.vertices[v], Eigen::Vector3d(kCorners[v][0], kCorners[v][1], kCorners[v][2]));
  ASSERT_EQ(m.triangles.size(), 12u);  // the quad as a fan: (4 5 6), (4 6 7)
  for (std::size_t t = 0; t < 10; ++t)
    EXPECT_EQ(m.triangles[t], Eigen::Vector3i(kFaces[t][0], kFaces[t][1], kFaces[t][2]));
  EXPECT_EQ(m.triangles[10], Eigen::Vector3i(4, 5, 6));
  EXPECT_EQ(m.triangles[11], Eigen::Vector3i(4, 6, 7));
  EXPECT_NEAR(m.volume(), 1.0, 1e-12);
}

TEST(PlyReader, AsciiAndBothBinaryByteOrdersReadTheSameCube) {
  expect_cube(parse_ply(ascii_cube(), "ascii"));
  expect_cube(parse_ply(binary_cube(false), "little"));
  expect_cube(parse_ply(binary_cube(true), "big"));
  // Windows line ends in the header, "vertex_index" and other type names.
  std::string crlf = ascii_cube();
  const std::size_t body = crlf.find("end_header\n") + 11;
  std::string head = crlf.substr(0, body), rest = crlf.substr(body);
  std::string converted;
  for (char c : head) converted += c == '\n' ? std::string("\r\n") : std::string(1, c);
  std::size_t at = converted.find("list uchar int vertex_indices");
  converted.replace(at, 29, "list uint8 int32 vertex_index");
  expect_cube(parse_ply(converted + rest, "crlf"));
}

void expect_ply_error(const std::string& bytes, const std::string& fragment) {
  test::expect_error([&] { parse_ply(bytes, "bad.ply"); }, {"bad.ply", fragment});
}

TEST(PlyReader, TruncatedOrOversizedBodiesAreInputErrors) {
  const std::string ascii = ascii_cube();
  const std::string binary = binary_cube(false);
  const std::size_t ascii_body = ascii.find("end_header\n") + 11;
  // Cut inside the vertices, inside the last face, inside the last element.
  expect_ply_error(ascii.substr(0, ascii_body + 40), "bytes of the file are left for them");
  expect_ply_error(ascii.substr(0, ascii.size() - 20), "face 9: a list of 3 values does not fit");
  expect_ply_error(binary.substr(0, binary.size() - 4), "1 edge items but only 4 bytes");
  // A face list whose count exceeds what the rest of the file can hold (int count type).
  std::string huge = header("binary_little_endian");
  huge.replace(huge.find("list uchar int"), 14, "list int int");
  for (const auto& c : kCorners) {
    put<float>(huge, 0.5f, false);
    for (double v : c) put<double>(huge, v, false);
    put<std::uint8_t>(huge, 200, false);
  }
  put<std::uint8_t>(huge, 7, false);
  put<std::int32_t>(huge, 2000000000, false);
  huge.append(600, '\0');
  expect_ply_error(huge, "does not fit in the rest of the file");
  // A negative count.
  std::string negative = huge.substr(0, huge.size() - 604);
  put<std::int32_t>(negative, -3, false);
  negative.append(600, '\0');
  expect_ply_error(negative, "does not fit in the rest of the file");
  // A header count no body could hold.
  std::string many = ascii;
  many.replace(many.find("element face 11"), 15, "element face 99999999999");
  expect_ply_error(many, "bytes of the file are left for them");
}

TEST(PlyReader, MalformedHeadersAndValuesAreInputErrors) {
  const std::string ascii = ascii_cube();
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = ascii;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  expect_ply_error("solid cube\n", "not a PLY file");
  expect_ply_error(with("format ascii", "format ebcdic"), "unknown format");
  expect_ply_error("ply\nformat ascii 1.0\nelement vertex 1\n", "no \"end_header\"");
  expect_ply_error(with("end_header\n", ""), "unknown keyword \"0.5\"");
  expect_ply_error(with("property double y", "property double why"), "lacks one of x, y, z");
  expect_ply_error(with("property uchar red", "property quad red"), "unknown type");
  expect_ply_error(with("list uchar int", "list float int"), "not an integer type");
  expect_ply_error(with("element vertex 8", "element vertex eight"), "not a whole number");
  expect_ply_error(with("comment written", "commentary written"), "unknown keyword");
  expect_ply_error(with("7 3 0 2 1", "7 3 0 2 1.5"), "not a value of the integer type");
  expect_ply_error(with("7 3 0 2 1", "7 3 0 2 8"), "out of range");
  expect_ply_error(with("7 3 0 2 1", "7 0"), "has no vertex indices");
  expect_ply_error(with("0.5 0 0 0", "0.5 zero 0 0"), "\"zero\" is not a number");
}

}  // namespace
}  // namespace cmg
