// Meshes a Gmsh .geo file in 2D and writes it as MSH (4.1 ASCII unless told otherwise), through the
// Gmsh C++ API (Debian's libgmsh-dev), for machines without the gmsh program. The settings are fixed
// (one thread, fixed seed, Frontal-Delaunay) so the same .geo gives the same mesh.
//   g++ -O1 scripts/geo-to-msh.cpp -o /tmp/geo-to-msh -lgmsh
//   /tmp/geo-to-msh scenes/plate-holes.geo scenes/plate-holes.msh
//   /tmp/geo-to-msh [--format 2.2|4.1] [--binary] [--size-factor F] INPUT.geo OUTPUT.msh
// (the options make the MSH 2.2 and binary variants that seed the MSH fuzzer, scripts/fuzz.sh).
#include <gmsh.h>

#include <iostream>
#include <string>
#include <vector>

int main(int argc, char** argv) {
  double format = 4.1, size_factor = 1.0;
  bool binary = false;
  std::vector<std::string> files;
  for (int k = 1; k < argc; ++k) {
    const std::string a = argv[k];
    if (a == "--binary") binary = true;
    else if (a == "--format" && k + 1 < argc) format = std::stod(argv[++k]);
    else if (a == "--size-factor" && k + 1 < argc) size_factor = std::stod(argv[++k]);
    else files.push_back(a);
  }
  if (files.size() != 2 || (format != 4.1 && format != 2.2)) {
    std::cerr << "usage: geo-to-msh [--format 2.2|4.1] [--binary] [--size-factor F] INPUT.geo OUTPUT.msh\n";
    return 2;
  }
  try {
    gmsh::initialize(0, nullptr, false);
    gmsh::option::setNumber("General.Terminal", 1);
    gmsh::option::setNumber("General.NumThreads", 1);
    gmsh::option::setNumber("Mesh.Algorithm", 6);
    gmsh::option::setNumber("Mesh.RandomSeed", 1);
    gmsh::open(files[0]);
    gmsh::option::setNumber("Mesh.MeshSizeFactor", size_factor);
    gmsh::model::mesh::generate(2);
    gmsh::option::setNumber("Mesh.MshFileVersion", format);
    gmsh::option::setNumber("Mesh.Binary", binary ? 1 : 0);
    gmsh::write(files[1]);
    gmsh::finalize();
  } catch (const std::string& e) {
    std::cerr << "geo-to-msh: " << e << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "geo-to-msh: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
