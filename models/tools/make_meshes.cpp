// Writes the visual meshes of the KR 210 R2700 extra twin as binary STL files.
//
//   make_meshes <output folder>
//
// Every mesh is a union of a few closed, outward-oriented primitives (boxes and
// 24-segment cylinders) expressed in its link's frame (see models/README.md: at the
// zero pose every link frame is aligned with the robot base, x forward along the
// arm, z up). The output is deterministic: the same program writes the same bytes.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

namespace {

struct V3 {
  double x, y, z;
};
V3 operator-(V3 a, V3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V3 cross(V3 a, V3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

struct Tri {
  V3 a, b, c;  // counter-clockwise seen from outside
};

using Mesh = std::vector<Tri>;

void quad(Mesh& m, V3 a, V3 b, V3 c, V3 d) {  // a-b-c-d counter-clockwise from outside
  m.push_back({a, b, c});
  m.push_back({a, c, d});
}

// Axis-aligned box from corner lo to corner hi.
void box(Mesh& m, V3 lo, V3 hi) {
  const double x0 = lo.x, y0 = lo.y, z0 = lo.z, x1 = hi.x, y1 = hi.y, z1 = hi.z;
  quad(m, {x0, y0, z0}, {x0, y1, z0}, {x1, y1, z0}, {x1, y0, z0});  // -z
  quad(m, {x0, y0, z1}, {x1, y0, z1}, {x1, y1, z1}, {x0, y1, z1});  // +z
  quad(m, {x0, y0, z0}, {x1, y0, z0}, {x1, y0, z1}, {x0, y0, z1});  // -y
  quad(m, {x0, y1, z0}, {x0, y1, z1}, {x1, y1, z1}, {x1, y1, z0});  // +y
  quad(m, {x0, y0, z0}, {x0, y0, z1}, {x0, y1, z1}, {x0, y1, z0});  // -x
  quad(m, {x1, y0, z0}, {x1, y1, z0}, {x1, y1, z1}, {x1, y0, z1});  // +x
}

// Cylinder of radius r along one coordinate axis (0 = x, 1 = y, 2 = z) from s0 to
// s1 on that axis, centred at (u, v) on the other two axes (in cyclic order).
void cylinder(Mesh& m, int axis, double r, double s0, double s1, double u, double v) {
  constexpr int kSegments = 24;
  // Map (axial, cyclic-next, cyclic-next-next) to xyz so the frame is right-handed.
  auto at = [axis](double s, double p, double q) -> V3 {
    if (axis == 0) return {s, p, q};
    if (axis == 1) return {q, s, p};
    return {p, q, s};
  };
  const double kPi = 3.14159265358979323846;
  for (int i = 0; i < kSegments; ++i) {
    const double t0 = 2 * kPi * i / kSegments, t1 = 2 * kPi * (i + 1) / kSegments;
    const double p0 = u + r * std::cos(t0), q0 = v + r * std::sin(t0);
    const double p1 = u + r * std::cos(t1), q1 = v + r * std::sin(t1);
    // Side wall.
    quad(m, at(s0, p0, q0), at(s0, p1, q1), at(s1, p1, q1), at(s1, p0, q0));
    // End caps.
    m.push_back({at(s1, u, v), at(s1, p0, q0), at(s1, p1, q1)});
    m.push_back({at(s0, u, v), at(s0, p1, q1), at(s0, p0, q0)});
  }
}

void put_u32(std::FILE* f, std::uint32_t v) {
  unsigned char b[4] = {static_cast<unsigned char>(v), static_cast<unsigned char>(v >> 8),
                        static_cast<unsigned char>(v >> 16), static_cast<unsigned char>(v >> 24)};
  std::fwrite(b, 1, 4, f);
}

void put_f32(std::FILE* f, double d) {
  const float v = static_cast<float>(d);
  std::uint32_t u;
  std::memcpy(&u, &v, 4);
  put_u32(f, u);  // STL is little-endian
}

bool write_stl(const std::string& path, const std::string& name, const Mesh& m) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return false;
  char header[80] = {};
  std::snprintf(header, sizeof header, "kr210 twin visual mesh %s", name.c_str());
  std::fwrite(header, 1, 80, f);
  put_u32(f, static_cast<std::uint32_t>(m.size()));
  for (const Tri& t : m) {
    V3 n = cross(t.b - t.a, t.c - t.a);
    const double len = std::sqrt(n.x * n.x + n.y * n.y + n.z * n.z);
    if (len > 0) n = {n.x / len, n.y / len, n.z / len};
    for (V3 p : {n, t.a, t.b, t.c}) {
      put_f32(f, p.x);
      put_f32(f, p.y);
      put_f32(f, p.z);
    }
    const unsigned char attr[2] = {0, 0};
    std::fwrite(attr, 1, 2, f);
  }
  return std::fclose(f) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_meshes <output folder>\n");
    return 2;
  }
  const std::string dir = argv[1];
  struct Named {
    const char* name;
    Mesh mesh;
  };
  std::vector<Named> meshes;

  {  // Track (world frame): the rail beam under the carriage's 0..4 m travel.
    Mesh m;
    box(m, {-0.3, -0.25, 0.0}, {4.3, 0.25, 0.30});
    meshes.push_back({"track", m});
  }
  {  // Carriage (world-aligned, moves along x): the plate the robot stands on.
    Mesh m;
    box(m, {-0.5, -0.5, 0.30}, {0.5, 0.5, 0.52});
    meshes.push_back({"carriage", m});
  }
  {  // Base frame (robot base: x forward, origin on the carriage top).
    Mesh m;
    box(m, {-0.4, -0.4, 0.0}, {0.4, 0.4, 0.20});
    cylinder(m, 2, 0.33, 0.20, 0.28, 0.0, 0.0);
    meshes.push_back({"base_link", m});
  }
  {  // Rotating column: turntable plus the shoulder housing around A2.
    Mesh m;
    cylinder(m, 2, 0.38, 0.28, 0.45, 0.0, 0.0);
    box(m, {-0.35, -0.33, 0.45}, {0.45, 0.33, 0.90});
    meshes.push_back({"link_1", m});
  }
  {  // Link arm (frame on the A2 axis): hubs at A2 and A3, beam 1.15 m along x.
    Mesh m;
    cylinder(m, 1, 0.22, -0.20, 0.20, 0.0, 0.0);
    box(m, {0.0, -0.13, -0.15}, {1.15, 0.13, 0.15});
    cylinder(m, 1, 0.20, -0.20, 0.20, 0.0, 1.15);
    meshes.push_back({"link_2", m});
  }
  {  // Arm (frame on the A3 axis): A3 hub, motor block behind, forearm root.
    Mesh m;
    cylinder(m, 1, 0.20, -0.22, 0.22, 0.0, 0.0);
    box(m, {-0.55, -0.22, -0.25}, {0.0, 0.22, 0.20});
    box(m, {0.0, -0.17, -0.20}, {0.50, 0.17, 0.12});
    meshes.push_back({"link_3", m});
  }
  {  // Wrist housing (frame on the A4 axis): tube plus the fork around A5 (x 0.7).
    Mesh m;
    cylinder(m, 0, 0.14, 0.0, 0.55, 0.0, 0.0);
    box(m, {0.55, -0.16, -0.13}, {0.80, -0.11, 0.13});
    box(m, {0.55, 0.11, -0.13}, {0.80, 0.16, 0.13});
    meshes.push_back({"link_4", m});
  }
  {  // Wrist link 5 (frame at the wrist centre): A5 hub plus the nose toward A6.
    Mesh m;
    cylinder(m, 1, 0.11, -0.10, 0.10, 0.0, 0.0);
    box(m, {0.0, -0.09, -0.09}, {0.15, 0.09, 0.09});
    meshes.push_back({"link_5", m});
  }
  {  // Link 6 (frame on the A6 axis, 65 mm behind the flange): the flange disc.
    Mesh m;
    cylinder(m, 0, 0.10, 0.0, 0.065, 0.0, 0.0);
    meshes.push_back({"link_6", m});
  }

  for (const Named& n : meshes) {
    const std::string path = dir + "/" + n.name + ".stl";
    if (!write_stl(path, n.name, n.mesh)) {
      std::fprintf(stderr, "make_meshes: cannot write %s\n", path.c_str());
      return 1;
    }
    std::printf("%s: %zu triangles\n", path.c_str(), n.mesh.size());
  }
  return 0;
}
