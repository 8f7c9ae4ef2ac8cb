// Grid (4- or 8-connected) s-t minimum cut with Boost.Graph's Boykov-Kolmogorov max-flow on a compressed
// sparse row graph. CSR keeps the whole graph in a few flat arrays; an adjacency_list would allocate one
// property object per arc, which dominates the run time at a million arcs.
#include "graph_cut.hpp"

#include <algorithm>
#include <boost/graph/boykov_kolmogorov_max_flow.hpp>
#include <boost/graph/compressed_sparse_row_graph.hpp>
#include <boost/property_map/function_property_map.hpp>
#include <boost/property_map/property_map.hpp>
#include <cmath>
#include <cstdint>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "retarget/error.hpp"

namespace retarget::detail {

namespace {

using Graph = boost::compressed_sparse_row_graph<boost::directedS, boost::no_property, boost::no_property,
                                                 boost::no_property, std::uint32_t, std::uint32_t>;
using Edge = boost::graph_traits<Graph>::edge_descriptor;
using Cap = std::int32_t;

// Integer capacities make the flow exact and the cut independent of summation order. Energies here
// are O(10) per pixel, so 1/1024 resolution is ample and sums stay far below 2^31.
constexpr float kScale = 1024.0f;

Cap to_cap(float v) {
  if (!(v >= 0.0f)) return 0;
  return static_cast<Cap>(std::min(std::lround(v * kScale), 1L << 24));
}

}  // namespace

int solve_grid_cut(const GridCut& pb, std::vector<std::uint8_t>& labels) {
  const int w = pb.width, h = pb.height;
  const std::size_t n = static_cast<std::size_t>(w) * h;
  if (w <= 0 || h <= 0 || pb.cost0.size() != n || pb.cost1.size() != n || pb.right.size() != n ||
      pb.down.size() != n || labels.size() != n || pb.down_right.size() != pb.down_left.size() ||
      (!pb.down_right.empty() && pb.down_right.size() != n) ||
      (!pb.free_mask.empty() && pb.free_mask.size() != n))
    throw Error(ErrorKind::internal, "grid cut: arrays do not match the grid size");

  // Node ids of the free pixels, in scan order.
  std::vector<std::int32_t> node(n, -1);
  std::uint32_t nodes = 0;
  for (std::size_t p = 0; p < n; ++p)
    if (pb.free_mask.empty() || pb.free_mask[p]) node[p] = static_cast<std::int32_t>(nodes++);
  if (nodes == 0) return 0;
  const std::uint32_t src = nodes, sink = nodes + 1;

  // Neighbours in a fixed direction order; direction d's opposite is 7 - d. The diagonals are
  // used only when their weights are given.
  const bool diagonals = !pb.down_right.empty();
  const int dx[8] = {-1, 0, 1, -1, 1, -1, 0, 1}, dy[8] = {-1, -1, -1, 0, 0, 1, 1, 1};
  auto weight = [&](std::size_t p, int d) {
    switch (d) {
      case 0: return pb.down_right[p - w - 1];
      case 1: return pb.down[p - w];
      case 2: return pb.down_left[p - w + 1];
      case 3: return pb.right[p - 1];
      case 4: return pb.right[p];
      case 5: return pb.down_left[p];
      case 6: return pb.down[p];
      default: return pb.down_right[p];
    }
  };
  auto used = [&](int d) { return diagonals || (d != 0 && d != 2 && d != 5 && d != 7); };

  // Pass 1: degrees, slots of each direction, and terminal costs (fixed neighbours fold into them).
  std::vector<std::uint32_t> offset(nodes + 3, 0);
  std::vector<std::int8_t> slot(static_cast<std::size_t>(nodes) * 8, -1);
  std::vector<Cap> to_sink(nodes), from_src(nodes);
  {
    std::uint32_t u = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const std::size_t p = static_cast<std::size_t>(y) * w + x;
        if (node[p] < 0) continue;
        float c0 = pb.cost0[p], c1 = pb.cost1[p];
        int deg = 0;
        for (int d = 0; d < 8; ++d) {
          if (!used(d)) continue;
          const int qx = x + dx[d], qy = y + dy[d];
          if (qx < 0 || qy < 0 || qx >= w || qy >= h) continue;
          const std::size_t q = static_cast<std::size_t>(qy) * w + qx;
          if (node[q] >= 0) {
            slot[8 * static_cast<std::size_t>(u) + d] = static_cast<std::int8_t>(deg++);
          } else if (labels[q]) {
            c0 += weight(p, d);  // a fixed texture neighbour penalizes label 0 here
          } else {
            c1 += weight(p, d);
          }
        }
        // Only the difference of the two terminal costs matters for the cut.
        const float m = std::min(c0, c1);
        from_src[u] = to_cap(c0 - m);  // cut when p ends on the sink side (label 0)
        to_sink[u] = to_cap(c1 - m);   // cut when p stays on the source side (label 1)
        offset[u + 1] = offset[u] + deg + 2;
        ++u;
      }
    offset[src + 1] = offset[src] + nodes;
    offset[sink + 1] = offset[sink] + nodes;
  }
  const std::uint32_t arcs = offset[sink + 1];

  // Pass 2: arcs sorted by source (as CSR wants), with their capacities and reverse arcs.
  std::vector<std::pair<std::uint32_t, std::uint32_t>> arc(arcs);
  std::vector<Cap> cap(arcs, 0);
  std::vector<std::uint32_t> rev(arcs);
  {
    std::uint32_t u = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const std::size_t p = static_cast<std::size_t>(y) * w + x;
        if (node[p] < 0) continue;
        const std::uint32_t base = offset[u];
        int deg = 0;
        for (int d = 0; d < 8; ++d) {
          const int s = slot[8 * static_cast<std::size_t>(u) + d];
          if (s < 0) continue;
          const std::size_t q = static_cast<std::size_t>(y + dy[d]) * w + (x + dx[d]);
          const auto v = static_cast<std::uint32_t>(node[q]);
          const std::uint32_t e = base + s;
          arc[e] = {u, v};
          cap[e] = to_cap(weight(p, d));
          rev[e] = offset[v] + slot[8 * static_cast<std::size_t>(v) + (7 - d)];
          ++deg;
        }
        const std::uint32_t to_s = base + deg, to_t = base + deg + 1;
        arc[to_s] = {u, src};  // residual partner of src -> u, capacity 0
        rev[to_s] = offset[src] + u;
        arc[to_t] = {u, sink};
        cap[to_t] = to_sink[u];
        rev[to_t] = offset[sink] + u;
        arc[offset[src] + u] = {src, u};
        cap[offset[src] + u] = from_src[u];
        rev[offset[src] + u] = to_s;
        arc[offset[sink] + u] = {sink, u};  // residual partner of u -> sink, capacity 0
        rev[offset[sink] + u] = to_t;
        ++u;
      }
  }

  Graph g(boost::edges_are_sorted, arc.begin(), arc.end(), nodes + 2);

  // CSR keeps sorted input in order, so arc k is edge index k; check it once (cheap) rather than
  // trust it silently.
  {
    std::uint32_t k = 0;
    for (auto [it, end] = edges(g); it != end; ++it, ++k)
      if (it->idx != k || source(*it, g) != arc[k].first || target(*it, g) != arc[k].second)
        throw Error(ErrorKind::internal, "grid cut: unexpected CSR edge order");
  }
  arc = {};
  // Reverse arcs computed on demand from the index table (no table of descriptors).
  const auto reverse_of = [&](const Edge& e) { return Edge(target(e, g), rev[e.idx]); };
  const boost::function_property_map<decltype(reverse_of), Edge, Edge> rev_map(reverse_of);
  std::vector<Cap> residual(arcs, 0);
  std::vector<Edge> pred(nodes + 2);
  std::vector<boost::default_color_type> color(nodes + 2);
  std::vector<std::uint32_t> dist(nodes + 2, 0);

  const auto eidx = get(boost::edge_index, g);
  const auto vidx = get(boost::vertex_index, g);
  boost::boykov_kolmogorov_max_flow(g, boost::make_iterator_property_map(cap.begin(), eidx),
                                    boost::make_iterator_property_map(residual.begin(), eidx), rev_map,
                                    boost::make_iterator_property_map(pred.begin(), vidx),
                                    boost::make_iterator_property_map(color.begin(), vidx),
                                    boost::make_iterator_property_map(dist.begin(), vidx), vidx, src, sink);

  // The source tree (black) is the set reachable from the source: texture. Free (grey) vertices
  // are reachable from neither terminal and may go either way; they go to the sink side.
  for (std::size_t p = 0; p < n; ++p)
    if (node[p] >= 0) labels[p] = color[node[p]] == boost::black_color ? 1 : 0;
  return static_cast<int>(nodes);
}

}  // namespace retarget::detail
