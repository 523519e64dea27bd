// A 2 x 1 plate with two circular holes, for scenes/plate-holes.json.
// Made into scenes/plate-holes.msh (MSH 4.1 ASCII) by
//   g++ -O1 scripts/geo-to-msh.cpp -o /tmp/geo-to-msh -lgmsh && /tmp/geo-to-msh scenes/plate-holes.geo scenes/plate-holes.msh
// (or, with the gmsh program: gmsh -2 -format msh41 scenes/plate-holes.geo -o scenes/plate-holes.msh).
h = 0.08;     // target edge length
r = 0.2;      // hole radius

Point(1) = {0, 0, 0, h};
Point(2) = {2, 0, 0, h};
Point(3) = {2, 1, 0, h};
Point(4) = {0, 1, 0, h};
Line(1) = {1, 2};
Line(2) = {2, 3};
Line(3) = {3, 4};
Line(4) = {4, 1};
Curve Loop(1) = {1, 2, 3, 4};

// Hole k: center (cx, 0.5), four quarter arcs.
For k In {0:1}
  cx = 0.6 + 0.8 * k;
  c = newp; Point(c) = {cx, 0.5, 0, h};
  p1 = newp; Point(p1) = {cx + r, 0.5, 0, h};
  p2 = newp; Point(p2) = {cx, 0.5 + r, 0, h};
  p3 = newp; Point(p3) = {cx - r, 0.5, 0, h};
  p4 = newp; Point(p4) = {cx, 0.5 - r, 0, h};
  a1 = newc; Circle(a1) = {p1, c, p2};
  a2 = newc; Circle(a2) = {p2, c, p3};
  a3 = newc; Circle(a3) = {p3, c, p4};
  a4 = newc; Circle(a4) = {p4, c, p1};
  hole[k] = newll; Curve Loop(hole[k]) = {a1, a2, a3, a4};
  arcs~{k}[] = {a1, a2, a3, a4};
EndFor

Plane Surface(1) = {1, hole[0], hole[1]};

Physical Surface("plate", 1) = {1};
Physical Curve("bottom", 2) = {1};
Physical Curve("right", 3) = {2};
Physical Curve("top", 4) = {3};
Physical Curve("left", 5) = {4};
Physical Curve("hole_left", 6) = {arcs~{0}[]};
Physical Curve("hole_right", 7) = {arcs~{1}[]};
Physical Point("tip", 8) = {3};
