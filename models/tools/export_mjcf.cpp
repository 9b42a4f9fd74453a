// Writes the shipped MJCF (models/kr210_r2700_extra.xml): the default robot with no
// payload and its visual meshes, exactly as make_mjcf() produces it.
//
//   export_mjcf <output file>
#include <cstdio>
#include <exception>
#include <fstream>

#include "twin/models/robot.hpp"

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: export_mjcf <output file>\n");
    return 2;
  }
  try {
    using namespace twin::models;
    const std::string text = make_mjcf(load_default_robot(), barbell_payload(0));
    std::ofstream out(argv[1], std::ios::binary);
    out << text;
    out.close();
    if (!out) {
      std::fprintf(stderr, "export_mjcf: cannot write %s\n", argv[1]);
      return 1;
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "export_mjcf: %s\n", e.what());
    return 1;
  }
  return 0;
}
