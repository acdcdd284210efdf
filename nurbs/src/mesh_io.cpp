#include "semform/nurbs/mesh_io.h"

#include "semform/nurbs/atomic_write.h"
#include "semform/nurbs/error.h"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <random>
#include <unistd.h>

namespace semform {

namespace {
/// Why a write failed, from errno (set by the failing write or close).
std::string writeFailure(int err) {
  if (err == ENOSPC)
    return "writing failed: the disk is full (no space left on device)";
  if (err == EDQUOT)
    return "writing failed: the disk quota is exceeded";
  return std::string("writing failed: ") + (err ? std::strerror(err) : "I/O error");
}
} // namespace

void requireValidPath(const std::string& path, const std::string& what) {
  if (path.empty())
    throw InputError(what, "the path is empty");
  if (const auto nul = path.find('\0'); nul != std::string::npos) {
    std::string shown;
    for (char c : path)
      shown += c == '\0' ? std::string("\\0") : std::string(1, c);
    throw InputError(shown, what + " holds a NUL byte at position " + std::to_string(nul + 1) +
                                ", which no file name can hold (the path would be cut there)");
  }
}

void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write, bool binary) {
  requireValidPath(path);
  // Temporary name in the same folder so that rename() is atomic.
  std::random_device rd;
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(rd());
  try {
    {
      errno = 0;
      std::ofstream out(tmp, binary ? std::ios::binary | std::ios::trunc : std::ios::trunc);
      if (!out)
        throw InputError(path, std::string("cannot create the file: ") + std::strerror(errno));
      out.precision(17);
      try {
        write(out);
      } catch (const InputError&) {
        throw;
      } catch (const std::exception& e) {
        // A library writing through `out` (OpenVDB, OpenEXR) gave up: on a
        // full disk the stream's state says why better than its message.
        throw InputError(path, out ? std::string("writing failed: ") + e.what() : writeFailure(errno));
      }
      out.flush();
      if (!out)
        throw InputError(path, writeFailure(errno));
      out.close();
      if (out.fail())
        throw InputError(path, writeFailure(errno));
    }
    // On the disk before it is visible under its name: a crash or power
    // loss after the rename finds the whole new file, never an empty one.
    const int fd = ::open(tmp.c_str(), O_RDONLY | O_CLOEXEC);
    if (fd < 0 || ::fsync(fd) != 0) {
      const int err = errno;
      if (fd >= 0)
        ::close(fd);
      throw InputError(path, writeFailure(err));
    }
    ::close(fd);
    if (std::rename(tmp.c_str(), path.c_str()) != 0)
      throw InputError(path, std::string("cannot replace the file: ") + std::strerror(errno));
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  // The folder's entry too (best effort: not every file system can sync a folder).
  const auto slash = path.find_last_of('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  if (const int dfd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
}

} // namespace semform

namespace semform::nurbs {

MeshFormat meshFormatFromPath(const std::string& path) {
  const auto dot = path.find_last_of('.');
  std::string ext = dot == std::string::npos ? "" : path.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == "obj")
    return MeshFormat::Obj;
  if (ext == "ply")
    return MeshFormat::Ply;
  if (ext == "stl")
    return MeshFormat::Stl;
  throw InputError(path, "unknown mesh format '." + ext + "' (use .obj, .ply or .stl)");
}

void writeMesh(const std::string& path, const TriangleMesh& m) {
  writeMesh(path, m, meshFormatFromPath(path));
}

void writeMesh(const std::string& path, const TriangleMesh& m, MeshFormat format) {
  const auto V = [&](int i) -> const Vec3& { return m.vertices[static_cast<std::size_t>(i)]; };
  switch (format) {
  case MeshFormat::Obj:
    writeFileAtomically(path, [&](std::ostream& o) {
      o << "# semform tessellation, certified error bound " << m.errorBound << "\n";
      for (const auto& v : m.vertices)
        o << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
      int current = -1;
      for (std::size_t t = 0; t < m.triangles.size(); ++t) {
        if (m.faceIds[t] != current) {
          current = m.faceIds[t];
          o << "g face" << current << '_' << m.faceRoles[static_cast<std::size_t>(current)] << '\n';
        }
        o << "f " << m.triangles[t][0] + 1 << ' ' << m.triangles[t][1] + 1 << ' ' << m.triangles[t][2] + 1 << '\n';
      }
    });
    break;
  case MeshFormat::Ply:
    writeFileAtomically(path, [&](std::ostream& o) {
      o << "ply\nformat ascii 1.0\ncomment semform tessellation, certified error bound " << m.errorBound << '\n';
      for (std::size_t f = 0; f < m.faceRoles.size(); ++f)
        o << "comment face_id " << f << ' ' << m.faceRoles[f] << '\n';
      o << "element vertex " << m.vertices.size() << "\nproperty double x\nproperty double y\nproperty double z\n";
      o << "element face " << m.triangles.size()
        << "\nproperty list uchar int vertex_indices\nproperty int face_id\nend_header\n";
      for (const auto& v : m.vertices)
        o << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
      for (std::size_t t = 0; t < m.triangles.size(); ++t)
        o << "3 " << m.triangles[t][0] << ' ' << m.triangles[t][1] << ' ' << m.triangles[t][2] << ' ' << m.faceIds[t]
          << '\n';
    });
    break;
  case MeshFormat::Stl:
    writeFileAtomically(
        path,
        [&](std::ostream& o) {
          char header[80] = {};
          std::snprintf(header, sizeof header, "semform tessellation");
          o.write(header, 80);
          const auto n = static_cast<std::uint32_t>(m.triangles.size());
          o.write(reinterpret_cast<const char*>(&n), 4);
          for (const auto& t : m.triangles) {
            const Vec3 nrm = (V(t[1]) - V(t[0])).cross(V(t[2]) - V(t[0])).normalized();
            float buf[12];
            for (int k = 0; k < 3; ++k)
              buf[k] = static_cast<float>(nrm[k]);
            for (int c = 0; c < 3; ++c)
              for (int k = 0; k < 3; ++k)
                buf[3 + 3 * c + k] = static_cast<float>(V(t[static_cast<std::size_t>(c)])[k]);
            o.write(reinterpret_cast<const char*>(buf), sizeof buf);
            const std::uint16_t attr = 0;
            o.write(reinterpret_cast<const char*>(&attr), 2);
          }
        },
        true);
    break;
  }
}

} // namespace semform::nurbs
