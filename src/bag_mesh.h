// The bag's mesh file (fix membrane/bag): each node's role and the triangles, read and checked.
// Pure C++ (no LIGGGHTS): the fix turns a failure into its error message.
//
// Format (# starts a comment; blank lines are skipped):
//   nodes N
//   triangles M
//   Nodes
//   TAG ROLE            N lines, ROLE skin | base | cap | disc K (atom IDs as in the data file;
//                       K the atom ID of a core node)
//   Triangles
//   T1 T2 T3 KIND       M lines, KIND skin | septum; (x2 - x1) x (x3 - x1) points out of the bag
// Checked, each failure naming the line: malformed lines, counts, unknown or repeated tags, a
// repeated triangle or node within one, roles and kinds; the skin triangles must close (every
// edge in exactly two skin triangles, traversed oppositely: "caps that do not close" names an
// open edge; a triangle whose edges run the same way as its neighbours' faces inward and is
// named); a septum's edges are shared with another septum triangle or lie on the skin.
#ifndef JAMROD_BAG_MESH_H
#define JAMROD_BAG_MESH_H

#include <string>
#include <vector>

namespace jamrod {

// A node's role: skin (integrated by the deck), base (held), carried by a rigid body (cap or disc).
enum BagRole { BAG_SKIN = 0, BAG_BASE = 1, BAG_CARRIED = 2 };

struct BagTriangle {
  int tag[3];
  bool septum;   // KIND septum
  bool elastic;  // at least one skin node (an all-rigid triangle stores no energy)
  int line;      // its line in the file
  int index;     // its place in the Triangles section, from 1
};

struct BagMesh {
  std::vector<int> node_tag;        // mesh nodes, ascending atom IDs
  std::vector<int> node_role;       // per node: BagRole
  std::vector<int> node_line;       // per node: its line in the file
  std::vector<int> node_key;        // per node: K of role disc K, -1 for cap, 0 otherwise
  std::vector<int> node_of_tag;     // atom ID -> node index, -1 outside the mesh
  std::vector<int> carried_of_tag;  // atom ID -> carried-node index (cap and disc nodes), -1 otherwise
  std::vector<int> carried_body;    // per carried node: its rigid body
  std::vector<int> body_key;        // per rigid body: -1 the tip cap (first), else K, ascending
  std::vector<int> body_line;       // per rigid body: the line of its first node
  std::vector<BagTriangle> tris;
  int cap_body;                     // the tip cap's body, -1 without cap nodes
  int nelastic;                     // triangles with a skin node
  // FNV-1a over the triangles' tags in file order and their kinds (a reordered or edited mesh
  // changes it), kept to 52 bits so that a restart file's double holds it exactly
  double checksum;
};

struct BagMeshError {
  int line;          // 0: the file as a whole
  std::string what;  // what is wrong, naming the culprit
};

// Reads and checks `path` into `mesh`; false with `error` set at the first problem.
bool read_bag_mesh(const std::string &path, BagMesh &mesh, BagMeshError &error);

}  // namespace jamrod

#endif
