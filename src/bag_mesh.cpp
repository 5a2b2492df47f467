// The bag's mesh file: see bag_mesh.h for the format and the checks.
#include "bag_mesh.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <utility>

namespace jamrod {

namespace {

// A failure found deep in the reading, carried to read_bag_mesh().
struct Failure {
  int line;
  std::string what;
};

[[noreturn]] void fail(int line, const char *what) { throw Failure{line, what}; }

bool parse_int(const std::string &s, int &v) {
  char *end = NULL;
  const long x = strtol(s.c_str(), &end, 10);
  if (end == s.c_str() || *end != '\0') return false;
  v = (int)x;
  return true;
}

// A node line as read: atom ID, role, key (K of disc K, -1 cap, 0 otherwise), line.
struct NodeLine {
  int tag, role, key, line;
};

// The file's words, line by line, into the header counts, the node lines and the triangles.
class Reader {
 public:
  int nnodes = -1, ntris = -1;
  std::vector<NodeLine> nodes;
  std::vector<BagTriangle> tris;

  void read(const std::string &path) {
    std::ifstream in(path.c_str());
    if (!in) fail(0, "cannot open the file");
    std::string raw;
    while (std::getline(in, raw)) {
      ++line_no;
      const size_t hash = raw.find('#');
      text = hash == std::string::npos ? raw : raw.substr(0, hash);
      std::istringstream ss(text);
      words.clear();
      std::string word;
      while (ss >> word) words.push_back(word);
      if (!words.empty()) take_line();
    }
    if (section != 2) fail(0, "no 'Triangles' section");
    if ((int)tris.size() != ntris) {
      snprintf(what, sizeof(what), "the Triangles section has %d lines, the header says triangles %d",
               (int)tris.size(), ntris);
      fail(0, what);
    }
  }

 private:
  int section = 0;  // 0 header, 1 Nodes, 2 Triangles
  int line_no = 0;
  std::string text;
  std::vector<std::string> words;
  char what[768];

  void take_line() {
    if (words.size() == 1 && words[0] == "Nodes") {
      if (section != 0 || nnodes < 0 || ntris < 0)
        fail(line_no, "'Nodes' needs the 'nodes N' and 'triangles M' lines before it");
      section = 1;
    } else if (words.size() == 1 && words[0] == "Triangles") {
      if (section != 1) fail(line_no, "'Triangles' must follow the Nodes section");
      if ((int)nodes.size() != nnodes) {
        snprintf(what, sizeof(what), "the Nodes section has %d lines, the header says nodes %d", (int)nodes.size(),
                 nnodes);
        fail(line_no, what);
      }
      section = 2;
    } else if (section == 0) {
      header_line();
    } else if (section == 1) {
      node_line();
    } else {
      triangle_line();
    }
  }

  void header_line() {
    int n = 0;
    if (words.size() != 2 || (words[0] != "nodes" && words[0] != "triangles") || !parse_int(words[1], n) || n < 1) {
      snprintf(what, sizeof(what), "expected 'nodes N' or 'triangles M' (N, M >= 1), got '%s'", text.c_str());
      fail(line_no, what);
    }
    (words[0] == "nodes" ? nnodes : ntris) = n;
  }

  void node_line() {
    int tag = 0, key = 0;
    const std::vector<std::string> &w = words;
    const bool disc = w.size() == 3 && w[1] == "disc";
    if (!(w.size() == 2 || disc) || !parse_int(w[0], tag) || tag < 1 ||
        (!disc && w[1] != "skin" && w[1] != "base" && w[1] != "cap") || (disc && (!parse_int(w[2], key) || key < 1))) {
      snprintf(what, sizeof(what), "expected 'TAG ROLE' (TAG >= 1, ROLE skin, base, cap or disc K with K >= 1 a core "
               "atom ID), got '%s'", text.c_str());
      fail(line_no, what);
    }
    if ((int)nodes.size() >= nnodes) {
      snprintf(what, sizeof(what), "more node lines than nodes %d", nnodes);
      fail(line_no, what);
    }
    const NodeLine nl = {tag, w[1] == "skin" ? BAG_SKIN : (w[1] == "base" ? BAG_BASE : BAG_CARRIED),
                         disc ? key : (w[1] == "cap" ? -1 : 0), line_no};
    nodes.push_back(nl);
  }

  void triangle_line() {
    BagTriangle tr;
    const std::vector<std::string> &w = words;
    if (w.size() != 4 || !parse_int(w[0], tr.tag[0]) || !parse_int(w[1], tr.tag[1]) || !parse_int(w[2], tr.tag[2]) ||
        (w[3] != "skin" && w[3] != "septum")) {
      snprintf(what, sizeof(what), "expected 'T1 T2 T3 KIND' (atom IDs, KIND skin or septum), got '%s'", text.c_str());
      fail(line_no, what);
    }
    if ((int)tris.size() >= ntris) {
      snprintf(what, sizeof(what), "more triangle lines than triangles %d", ntris);
      fail(line_no, what);
    }
    tr.septum = w[3] == "septum";
    tr.elastic = false;
    tr.line = line_no;
    tr.index = (int)tris.size() + 1;
    tris.push_back(tr);
  }
};

// Nodes by ascending ID (each once), their lookup, and the rigid bodies: the cap (key -1) first,
// then one per disc key, ascending.
void index_nodes(const std::vector<NodeLine> &lines, BagMesh &m) {
  char what[256];
  std::vector<NodeLine> sorted(lines);
  std::stable_sort(sorted.begin(), sorted.end(), [](const NodeLine &a, const NodeLine &b) { return a.tag < b.tag; });
  for (size_t k = 0; k < sorted.size(); ++k) {
    m.node_tag.push_back(sorted[k].tag);
    m.node_role.push_back(sorted[k].role);
    m.node_line.push_back(sorted[k].line);
    m.node_key.push_back(sorted[k].key);
    if (k > 0 && sorted[k].tag == sorted[k - 1].tag) {
      snprintf(what, sizeof(what), "node %d is listed twice (line %d and line %d)", sorted[k].tag, sorted[k - 1].line,
               sorted[k].line);
      fail(sorted[k].line, what);
    }
  }
  const int maxtag = m.node_tag.back();
  m.node_of_tag.assign(maxtag + 1, -1);
  m.carried_of_tag.assign(maxtag + 1, -1);
  for (size_t k = 0; k < m.node_tag.size(); ++k)
    if (m.node_role[k] == BAG_CARRIED) m.body_key.push_back(m.node_key[k]);
  std::sort(m.body_key.begin(), m.body_key.end());
  m.body_key.erase(std::unique(m.body_key.begin(), m.body_key.end()), m.body_key.end());
  m.body_line.assign(m.body_key.size(), 0);
  m.cap_body = !m.body_key.empty() && m.body_key[0] == -1 ? 0 : -1;
  int ncarried = 0;
  for (size_t k = 0; k < m.node_tag.size(); ++k) {
    m.node_of_tag[m.node_tag[k]] = (int)k;
    if (m.node_role[k] != BAG_CARRIED) continue;
    m.carried_of_tag[m.node_tag[k]] = ncarried++;
    const int b = (int)(std::lower_bound(m.body_key.begin(), m.body_key.end(), m.node_key[k]) - m.body_key.begin());
    m.carried_body.push_back(b);
    if (m.body_line[b] == 0 || m.node_line[k] < m.body_line[b]) m.body_line[b] = m.node_line[k];
  }
}

// Known tags, three different nodes, no repeated triangle; which are elastic; the checksum.
void check_triangles(BagMesh &m) {
  char what[512];
  std::vector<std::pair<long long, int> > keys;  // sorted tag triple -> triangle
  const int maxtag = (int)m.node_of_tag.size() - 1;
  const long long base = (long long)maxtag + 1;
  m.nelastic = 0;
  unsigned long long hash = 1469598103934665603ULL;
  for (size_t e = 0; e < m.tris.size(); ++e) {
    BagTriangle &tr = m.tris[e];
    for (int q = 0; q < 3; ++q) {
      const int t = tr.tag[q];
      if (t < 1 || t > maxtag || m.node_of_tag[t] < 0) {
        snprintf(what, sizeof(what), "triangle node %d is not in the Nodes section", t);
        fail(tr.line, what);
      }
      if (m.node_role[m.node_of_tag[t]] == BAG_SKIN) tr.elastic = true;
    }
    if (tr.tag[0] == tr.tag[1] || tr.tag[1] == tr.tag[2] || tr.tag[0] == tr.tag[2]) {
      snprintf(what, sizeof(what), "triangle %d %d %d repeats a node", tr.tag[0], tr.tag[1], tr.tag[2]);
      fail(tr.line, what);
    }
    m.nelastic += tr.elastic;
    int s[3] = {tr.tag[0], tr.tag[1], tr.tag[2]};
    std::sort(s, s + 3);
    keys.push_back(std::make_pair(((long long)s[0] * base + s[1]) * base + s[2], (int)e));
    const unsigned long long words[4] = {(unsigned long long)tr.tag[0], (unsigned long long)tr.tag[1],
                                         (unsigned long long)tr.tag[2], (unsigned long long)tr.septum};
    for (int q = 0; q < 4; ++q) {
      hash ^= words[q];
      hash *= 1099511628211ULL;
    }
  }
  m.checksum = (double)(hash & ((1ULL << 52) - 1));
  std::sort(keys.begin(), keys.end());
  for (size_t k = 1; k < keys.size(); ++k)
    if (keys[k].first == keys[k - 1].first) {
      const int a = std::min(keys[k].second, keys[k - 1].second), b = std::max(keys[k].second, keys[k - 1].second);
      const BagTriangle &tb = m.tris[b];
      snprintf(what, sizeof(what), "triangle %d %d %d repeats the triangle of line %d", tb.tag[0], tb.tag[1],
               tb.tag[2], m.tris[a].line);
      fail(tb.line, what);
    }
}

// One directed edge of a triangle: the undirected key (lower ID first), triangle, direction.
struct Edge {
  long long key;
  int tri, dir;
  bool operator<(const Edge &o) const { return key < o.key || (key == o.key && tri < o.tri); }
};

// A skin triangle traversing a shared edge the way its neighbour does faces the other way: the
// one of the two with more such edges (a lone flipped triangle: all three) is named.
void report_inward(const BagMesh &m, const std::vector<int> &conflicts) {
  char what[768];
  int worst = -1;
  for (size_t e = 0; e < conflicts.size(); ++e)
    if (conflicts[e] > 0 && (worst < 0 || conflicts[e] > conflicts[worst])) worst = (int)e;
  if (worst < 0) return;
  const BagTriangle &t = m.tris[worst];
  snprintf(what, sizeof(what),
           "triangle %d (%d %d %d) faces inward: %d of its edges run the same way as the neighbouring triangle's; "
           "order every triangle so (x2 - x1) x (x3 - x1) points out of the bag", t.index, t.tag[0], t.tag[1],
           t.tag[2], conflicts[worst]);
  fail(t.line, what);
}

void check_edge_group(const BagMesh &m, const std::vector<Edge> &list, size_t k, size_t j, bool septum,
                      const std::vector<Edge> &skin, std::vector<int> &conflicts) {
  char what[768];
  const long long base = (long long)m.node_of_tag.size();
  const int count = (int)(j - k);
  const int a = (int)(list[k].key / base), b = (int)(list[k].key % base);
  const BagTriangle &t1 = m.tris[list[k].tri];
  if (!septum && count == 1) {
    snprintf(what, sizeof(what),
             "caps that do not close: edge %d-%d belongs to one skin triangle only (%d %d %d at line %d); every "
             "edge must be shared by exactly two", a, b, t1.tag[0], t1.tag[1], t1.tag[2], t1.line);
    fail(t1.line, what);
  }
  if (septum && count == 1) {
    const Edge probe = {list[k].key, -1, 0};
    const std::vector<Edge>::const_iterator it = std::lower_bound(skin.begin(), skin.end(), probe);
    if (it == skin.end() || it->key != list[k].key) {
      snprintf(what, sizeof(what),
               "caps that do not close: septum edge %d-%d (triangle %d %d %d) is neither shared with another "
               "septum triangle nor on the skin", a, b, t1.tag[0], t1.tag[1], t1.tag[2]);
      fail(t1.line, what);
    }
  }
  if (count > 2) {
    snprintf(what, sizeof(what), "edge %d-%d belongs to %d %s triangles (lines %d, %d, %d...): the surface "
             "must be a closed 2-manifold", a, b, count, septum ? "septum" : "skin", t1.line,
             m.tris[list[k + 1].tri].line, m.tris[list[k + 2].tri].line);
    fail(t1.line, what);
  }
  if (count == 2 && list[k].dir == list[k + 1].dir) {
    ++conflicts[list[k].tri];
    ++conflicts[list[k + 1].tri];
  }
}

// Skin triangles: every edge in exactly two, traversed in opposite directions (a closed,
// consistently oriented surface). Septum triangles: an edge in one septum triangle lies on the
// skin (the disc's rim), an edge in two is traversed oppositely.
void check_closed(const BagMesh &m) {
  const long long base = (long long)m.node_of_tag.size();
  std::vector<Edge> skin, septum;
  for (size_t e = 0; e < m.tris.size(); ++e)
    for (int q = 0; q < 3; ++q) {
      const int a = m.tris[e].tag[q], b = m.tris[e].tag[(q + 1) % 3];
      const Edge ed = {(long long)std::min(a, b) * base + std::max(a, b), (int)e, a < b ? 1 : -1};
      (m.tris[e].septum ? septum : skin).push_back(ed);
    }
  std::sort(skin.begin(), skin.end());
  std::sort(septum.begin(), septum.end());
  std::vector<int> conflicts(m.tris.size(), 0);
  for (int pass = 0; pass < 2; ++pass) {
    const std::vector<Edge> &list = pass ? septum : skin;
    for (size_t k = 0; k < list.size();) {
      size_t j = k;
      while (j < list.size() && list[j].key == list[k].key) ++j;
      check_edge_group(m, list, k, j, pass == 1, skin, conflicts);
      k = j;
    }
  }
  report_inward(m, conflicts);
}

}  // namespace

bool read_bag_mesh(const std::string &path, BagMesh &mesh, BagMeshError &error) {
  try {
    Reader reader;
    reader.read(path);
    mesh = BagMesh();
    mesh.tris = reader.tris;
    index_nodes(reader.nodes, mesh);
    check_triangles(mesh);
    check_closed(mesh);
  } catch (const Failure &f) {
    error.line = f.line;
    error.what = f.what;
    return false;
  }
  return true;
}

}  // namespace jamrod
