// Meshes a Gmsh .geo file in 2D and writes it as MSH 4.1 ASCII, through the Gmsh C++ API (Debian's
// libgmsh-dev), for machines without the gmsh program. The settings are fixed (one thread, fixed
// seed, Frontal-Delaunay) so the same .geo gives the same mesh.
//   g++ -O1 scripts/geo-to-msh.cpp -o /tmp/geo-to-msh -lgmsh
//   /tmp/geo-to-msh scenes/plate-holes.geo scenes/plate-holes.msh
#include <gmsh.h>

#include <iostream>
#include <string>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: geo-to-msh INPUT.geo OUTPUT.msh\n";
    return 2;
  }
  try {
    gmsh::initialize(0, nullptr, false);
    gmsh::option::setNumber("General.Terminal", 1);
    gmsh::option::setNumber("General.NumThreads", 1);
    gmsh::option::setNumber("Mesh.Algorithm", 6);
    gmsh::option::setNumber("Mesh.RandomSeed", 1);
    gmsh::open(argv[1]);
    gmsh::model::mesh::generate(2);
    gmsh::option::setNumber("Mesh.MshFileVersion", 4.1);
    gmsh::option::setNumber("Mesh.Binary", 0);
    gmsh::write(argv[2]);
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
