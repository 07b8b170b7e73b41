#pragma once
// PLY reader (ASCII, binary little- and big-endian) for the surface only: the vertex element's
// x, y, z and the face element's index list; every other element and property is skipped.
//
// Why not assimp's importer (which reads the other formats): fuzzing found it writing to freed
// memory, allocating 7 GB for a truncated ASCII body, and trusting header counts. CGAL's reader
// sizes a face's index list from the file unchecked. This one bounds every count by the bytes
// left in the file before it allocates, and refuses malformed input with an InputError.
#include <filesystem>
#include <string>

#include "models/mesh.h"

namespace cmg {

/// The vertices and faces of a PLY file, as read: polygons are split into triangle fans, faces
/// with one or two indices (points, lines) are dropped. No welding or repair (load_mesh does
/// that). Throws InputError naming the file, and where it can the line or element and item.
Mesh read_ply(const std::filesystem::path& file);

/// The same on bytes already in memory; `name` is used in messages.
Mesh parse_ply(const std::string& bytes, const std::string& name);

}  // namespace cmg
