#include "models/ply_reader.h"

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <vector>

#include "models/atomic_file.h"
#include "models/error.h"

namespace cmg {
namespace {

enum class Format { ascii, binary_little_endian, binary_big_endian };
enum class Type { int8, uint8, int16, uint16, int32, uint32, float32, float64 };

struct Property {
  std::string name;
  Type type = Type::float32;
  bool list = false;
  Type count_type = Type::uint8;
};

struct Element {
  std::string name;
  std::uint64_t count = 0;
  std::vector<Property> properties;
};

bool parse_type(const std::string& word, Type& type) {
  static const std::pair<const char*, Type> kNames[] = {
      {"char", Type::int8},      {"int8", Type::int8},       {"uchar", Type::uint8},
      {"uint8", Type::uint8},    {"short", Type::int16},     {"int16", Type::int16},
      {"ushort", Type::uint16},  {"uint16", Type::uint16},   {"int", Type::int32},
      {"int32", Type::int32},    {"uint", Type::uint32},     {"uint32", Type::uint32},
      {"float", Type::float32},  {"float32", Type::float32}, {"double", Type::float64},
      {"float64", Type::float64}};
  for (const auto& [name, t] : kNames)
    if (word == name) {
      type = t;
      return true;
    }
  return false;
}

std::size_t size_of(Type type) {
  switch (type) {
    case Type::int8:
    case Type::uint8:
      return 1;
    case Type::int16:
    case Type::uint16:
      return 2;
    case Type::int32:
    case Type::uint32:
    case Type::float32:
      return 4;
    case Type::float64:
      return 8;
  }
  return 8;
}

bool is_integer(Type type) {
  return type != Type::float32 && type != Type::float64;
}

// Reads one value at a time from the body, ASCII tokens or binary scalars, never past its end.
class BodyCursor {
 public:
  BodyCursor(const std::string& bytes, std::size_t start, Format format, const std::string& name)
      : data_(bytes.data()), pos_(start), end_(bytes.size()), format_(format), name_(name) {}

  std::size_t remaining() const { return end_ - pos_; }

  double read(Type type, const Element& element, std::uint64_t item) {
    return format_ == Format::ascii ? read_ascii(type, element, item)
                                    : read_binary(type, element, item);
  }

 private:
  [[noreturn]] void fail(const Element& element, std::uint64_t item, const std::string& why) {
    throw InputError("mesh " + name_ + ": PLY " + element.name + " " + std::to_string(item) + ": " +
                     why);
  }

  double read_ascii(Type type, const Element& element, std::uint64_t item) {
    auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
    while (pos_ < end_ && space(data_[pos_])) ++pos_;
    if (pos_ == end_) fail(element, item, "the file ends before the values its header declares");
    std::size_t stop = pos_;
    while (stop < end_ && !space(data_[stop])) ++stop;
    const char* first = data_ + pos_;
    const char* last = data_ + stop;
    if (*first == '+') ++first;  // from_chars takes no plus sign
    double value = 0.0;
    const auto [ptr, ec] = std::from_chars(first, last, value);
    if (ec != std::errc() || ptr != last) {
      std::ostringstream why;
      why << '"';
      why.write(data_ + pos_, static_cast<std::streamsize>(std::min<std::size_t>(stop - pos_, 40)));
      why << "\" is not a number";
      fail(element, item, why.str());
    }
    pos_ = stop;
    return checked(value, type, element, item);
  }

  double read_binary(Type type, const Element& element, std::uint64_t item) {
    const std::size_t size = size_of(type);
    if (remaining() < size)
      fail(element, item, "the file ends before the values its header declares");
    unsigned char b[8];
    std::memcpy(b, data_ + pos_, size);
    pos_ += size;
    const bool big = format_ == Format::binary_big_endian;
    if (big != (std::endian::native == std::endian::big)) std::reverse(b, b + size);
    double value = 0.0;
    switch (type) {
      case Type::int8:
        value = static_cast<std::int8_t>(b[0]);
        break;
      case Type::uint8:
        value = b[0];
        break;
      case Type::int16:
        value = load<std::int16_t>(b);
        break;
      case Type::uint16:
        value = load<std::uint16_t>(b);
        break;
      case Type::int32:
        value = load<std::int32_t>(b);
        break;
      case Type::uint32:
        value = load<std::uint32_t>(b);
        break;
      case Type::float32:
        value = load<float>(b);
        break;
      case Type::float64:
        value = load<double>(b);
        break;
    }
    return value;
  }

  template <class T>
  static double load(const unsigned char* b) {
    T t;
    std::memcpy(&t, b, sizeof(T));
    return static_cast<double>(t);
  }

  // An ASCII integer property must hold an integer its type can represent.
  double checked(double value, Type type, const Element& element, std::uint64_t item) {
    if (!is_integer(type)) return value;
    const bool is_signed = type == Type::int8 || type == Type::int16 || type == Type::int32;
    const double bits = 8.0 * static_cast<double>(size_of(type));
    const double lo = is_signed ? -std::exp2(bits - 1) : 0.0;
    const double hi = is_signed ? std::exp2(bits - 1) - 1 : std::exp2(bits) - 1;
    if (!(value == std::floor(value) && value >= lo && value <= hi)) {
      std::ostringstream s;
      s << value << " is not a value of the integer type its header declares";
      fail(element, item, s.str());
    }
    return value;
  }

  const char* data_;
  std::size_t pos_;
  std::size_t end_;
  Format format_;
  const std::string& name_;
};

struct Header {
  Format format = Format::ascii;
  std::vector<Element> elements;
  std::size_t body = 0;  // offset of the first byte after "end_header"
};

Header parse_header(const std::string& bytes, const std::string& name) {
  Header header;
  std::size_t pos = 0;
  int number = 0;
  bool have_format = false;
  auto error = [&](const std::string& why) {
    throw InputError("mesh " + name + ": PLY header line " + std::to_string(number) + ": " + why);
  };
  while (true) {
    const std::size_t eol = bytes.find('\n', pos);
    if (eol == std::string::npos)
      throw InputError("mesh " + name + ": PLY header has no \"end_header\" line");
    std::string line = bytes.substr(pos, eol - pos);
    pos = eol + 1;
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::istringstream words(line);
    std::string keyword;
    words >> keyword;
    if (number == 1) {
      if (keyword != "ply" || (words >> keyword))
        throw InputError("mesh " + name + ": not a PLY file (the first line is not \"ply\")");
      continue;
    }
    if (keyword == "end_header") break;
    if (keyword.empty() || keyword == "comment" || keyword == "obj_info") continue;
    if (keyword == "format") {
      std::string format, version;
      if (!(words >> format >> version)) error("\"format\" needs a format and a version");
      if (format == "ascii")
        header.format = Format::ascii;
      else if (format == "binary_little_endian")
        header.format = Format::binary_little_endian;
      else if (format == "binary_big_endian")
        header.format = Format::binary_big_endian;
      else
        error("unknown format \"" + format + "\"");
      have_format = true;
    } else if (keyword == "element") {
      Element element;
      std::string count;
      if (!(words >> element.name >> count)) error("\"element\" needs a name and a count");
      const auto [ptr, ec] =
          std::from_chars(count.data(), count.data() + count.size(), element.count);
      if (ec != std::errc() || ptr != count.data() + count.size())
        error("element count \"" + count + "\" is not a whole number");
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      if (header.elements.empty()) error("a property before any element");
      Property property;
      std::string type;
      if (!(words >> type)) error("\"property\" needs a type and a name");
      if (type == "list") {
        std::string count_type, item_type;
        property.list = true;
        if (!(words >> count_type >> item_type >> property.name))
          error("\"property list\" needs a count type, an item type and a name");
        if (!parse_type(count_type, property.count_type) || !is_integer(property.count_type))
          error("list count type \"" + count_type + "\" is not an integer type");
        if (!parse_type(item_type, property.type)) error("unknown type \"" + item_type + "\"");
      } else {
        if (!parse_type(type, property.type)) error("unknown type \"" + type + "\"");
        if (!(words >> property.name)) error("\"property\" needs a name");
      }
      header.elements.back().properties.push_back(std::move(property));
    } else {
      error("unknown keyword \"" + keyword + "\"");
    }
  }
  if (!have_format) throw InputError("mesh " + name + ": PLY header has no \"format\" line");
  header.body = pos;
  return header;
}

// Fewest bytes one item of the element can take: a count beyond remaining / this cannot be there.
std::size_t min_item_bytes(const Element& element, Format format) {
  std::size_t bytes = 0;
  for (const Property& p : element.properties)
    bytes += format == Format::ascii ? 2 : size_of(p.list ? p.count_type : p.type);
  return std::max<std::size_t>(bytes, 1);
}

}  // namespace

Mesh parse_ply(const std::string& bytes, const std::string& name) {
  const Header header = parse_header(bytes, name);
  BodyCursor cursor(bytes, header.body, header.format, name);

  const Element* vertex = nullptr;
  for (const Element& e : header.elements)
    if (e.name == "vertex") vertex = &e;
  if (!vertex) throw InputError("mesh " + name + ": PLY header declares no vertex element");
  int xyz[3] = {-1, -1, -1};
  for (std::size_t k = 0; k < vertex->properties.size(); ++k)
    for (int c = 0; c < 3; ++c)
      if (vertex->properties[k].name == std::string(1, char('x' + c)) &&
          !vertex->properties[k].list)
        xyz[c] = static_cast<int>(k);
  if (xyz[0] < 0 || xyz[1] < 0 || xyz[2] < 0)
    throw InputError("mesh " + name + ": PLY vertex element lacks one of x, y, z");
  if (vertex->count > static_cast<std::uint64_t>(std::numeric_limits<int>::max()))
    throw InputError("mesh " + name + ": PLY declares " + std::to_string(vertex->count) +
                     " vertices, more than a mesh can index");

  Mesh mesh;
  std::vector<double> row;
  std::vector<double> indices;
  for (const Element& element : header.elements) {
    const bool is_vertex = &element == vertex;
    const bool is_face = element.name == "face";
    int face_list = -1;
    if (is_face)
      for (std::size_t k = 0; k < element.properties.size(); ++k)
        if (element.properties[k].list && (element.properties[k].name == "vertex_indices" ||
                                           element.properties[k].name == "vertex_index"))
          face_list = static_cast<int>(k);
    if (element.properties.empty()) continue;  // no bytes to read
    if (element.count > cursor.remaining() / min_item_bytes(element, header.format))
      throw InputError("mesh " + name + ": PLY header declares " + std::to_string(element.count) +
                       " " + element.name + " items but only " +
                       std::to_string(cursor.remaining()) + " bytes of the file are left for them");
    if (is_vertex) mesh.vertices.reserve(element.count);
    row.assign(element.properties.size(), 0.0);
    for (std::uint64_t item = 0; item < element.count; ++item) {
      for (std::size_t k = 0; k < element.properties.size(); ++k) {
        const Property& p = element.properties[k];
        if (!p.list) {
          row[k] = cursor.read(p.type, element, item);
          continue;
        }
        const double n = cursor.read(p.count_type, element, item);
        const std::size_t item_bytes = header.format == Format::ascii ? 2 : size_of(p.type);
        if (n < 0 || n > static_cast<double>(cursor.remaining() / item_bytes))
          throw InputError("mesh " + name + ": PLY " + element.name + " " + std::to_string(item) +
                           ": a list of " + std::to_string(static_cast<long long>(n)) +
                           " values does not fit in the rest of the file");
        const bool keep = static_cast<int>(k) == face_list;
        if (keep) indices.clear();
        for (std::size_t i = 0; i < static_cast<std::size_t>(n); ++i) {
          const double v = cursor.read(p.type, element, item);
          if (keep) indices.push_back(v);
        }
      }
      if (is_vertex) {
        mesh.vertices.emplace_back(row[xyz[0]], row[xyz[1]], row[xyz[2]]);
      } else if (face_list >= 0) {
        if (indices.empty())
          throw InputError("mesh " + name + ": PLY face " + std::to_string(item) +
                           " has no vertex indices");
        for (const double v : indices)
          if (!(v >= 0 && v < static_cast<double>(vertex->count) && v == std::floor(v)))
            throw InputError("mesh " + name + ": PLY face " + std::to_string(item) +
                             ": vertex index " + std::to_string(static_cast<long long>(v)) +
                             " is out of range (there are " + std::to_string(vertex->count) +
                             " vertices)");
        // A polygon becomes a fan from its first corner; one or two indices carry no surface.
        for (std::size_t i = 2; i < indices.size(); ++i)
          mesh.triangles.emplace_back(static_cast<int>(indices[0]),
                                      static_cast<int>(indices[i - 1]),
                                      static_cast<int>(indices[i]));
      }
    }
  }
  return mesh;
}

Mesh read_ply(const std::filesystem::path& file) {
  return parse_ply(read_file(file), file.string());
}

}  // namespace cmg
