#pragma once

#include "semform/nurbs/tessellation.h"

#include <string>

namespace semform::nurbs {

enum class MeshFormat { Obj, Ply, Stl };

/// Format from the file extension (.obj, .ply, .stl; case-insensitive).
/// Throws InputError naming the path for any other extension.
MeshFormat meshFormatFromPath(const std::string& path);

/// Writes the mesh atomically. OBJ: one group per B-rep face role; PLY
/// (ASCII): a `face_id` property per triangle and a comment listing the
/// face roles; STL (binary): triangles with normals. Throws InputError on
/// I/O failure, leaving no partial file.
void writeMesh(const std::string& path, const TriangleMesh& mesh);
void writeMesh(const std::string& path, const TriangleMesh& mesh, MeshFormat format);

} // namespace semform::nurbs
