//! Connectivity of a welded mesh: edges, one-rings, boundary loops, components, non-manifold edges.
//!
//! Built once per mesh (`Topology::new`) and shared by every stage that walks the surface. Triangles
//! with a repeated corner (degenerate after welding) carry no edges.

use std::collections::{BinaryHeap, HashMap};

use glam::DVec3;

use crate::mesh::Mesh;
use crate::nearest_first::NearestFirst;

/// Edge and vertex adjacency of a mesh.
#[derive(Debug, Clone)]
pub struct Topology {
    /// #E undirected edges `[a, b]` with `a < b`, in order of first appearance.
    pub edges: Vec<[u32; 2]>,
    /// #E faces incident to each edge (1 on a boundary, 2 inside, more on a non-manifold edge).
    pub edge_faces: Vec<Vec<u32>>,
    /// #F x 3 edge indices: edge `k` of triangle `f` joins corners
    /// `k` and `k + 1 (mod 3)`; `u32::MAX` for a degenerate triangle's collapsed edge.
    pub triangle_edges: Vec<[u32; 3]>,
    /// CSR one-ring: the neighbours of vertex `v` are `neighbors[neighbor_offsets[v]..neighbor_offsets[v + 1]]`, sorted.
    pub neighbor_offsets: Vec<u32>,
    pub neighbors: Vec<u32>,
    /// Boundary loops, each an ordered cycle of vertices following the faces' orientation.
    pub boundary_loops: Vec<Vec<u32>>,
    /// Edges with more than two incident faces.
    pub non_manifold_edges: Vec<u32>,
    /// #F connected-component id of each triangle (components joined through shared vertices).
    pub face_component: Vec<u32>,
    /// #V connected-component id of each vertex (`u32::MAX` for a vertex no face uses).
    pub vertex_component: Vec<u32>,
    pub component_count: usize,
}

impl Topology {
    /// Builds the adjacency of `mesh`.
    pub fn new(mesh: &Mesh) -> Topology {
        let vertex_count = mesh.vertex_count();
        let mut edge_index: HashMap<(u32, u32), u32> = HashMap::with_capacity(mesh.triangle_count() * 2);
        let mut edges = Vec::new();
        let mut edge_faces: Vec<Vec<u32>> = Vec::new();
        let mut triangle_edges = Vec::with_capacity(mesh.triangle_count());
        for (f, tri) in mesh.triangles.iter().enumerate() {
            let mut te = [u32::MAX; 3];
            for k in 0..3 {
                let (a, b) = (tri[k], tri[(k + 1) % 3]);
                if a == b {
                    continue;
                }
                let key = (a.min(b), a.max(b));
                let e = *edge_index.entry(key).or_insert_with(|| {
                    edges.push([key.0, key.1]);
                    edge_faces.push(Vec::with_capacity(2));
                    (edges.len() - 1) as u32
                });
                edge_faces[e as usize].push(f as u32);
                te[k] = e;
            }
            triangle_edges.push(te);
        }

        let (neighbor_offsets, neighbors) = one_rings(vertex_count, &edges);
        let non_manifold_edges = (0..edges.len() as u32).filter(|&e| edge_faces[e as usize].len() > 2).collect();
        let boundary_loops = boundary_loops(mesh, &triangle_edges, &edge_faces);
        let (face_component, vertex_component, component_count) = components(mesh, vertex_count);

        Topology { edges, edge_faces, triangle_edges, neighbor_offsets, neighbors, boundary_loops, non_manifold_edges, face_component, vertex_component, component_count }
    }

    /// The sorted one-ring neighbours of vertex `v`.
    pub fn one_ring(&self, v: u32) -> &[u32] {
        let v = v as usize;
        &self.neighbors[self.neighbor_offsets[v] as usize..self.neighbor_offsets[v + 1] as usize]
    }

    /// Distances along the edges (lengths from `positions`, #V) from the nearest of `sources` to
    /// every vertex, up to `limit` (beyond it, and where no edge path leads: infinity). Dijkstra.
    pub fn edge_distances(&self, positions: &[DVec3], sources: &[usize], limit: f64) -> Vec<f64> {
        let mut distances = vec![f64::INFINITY; positions.len()];
        let mut heap = BinaryHeap::new();
        for &s in sources {
            distances[s] = 0.0;
            heap.push(NearestFirst(0.0, s as u32));
        }
        while let Some(NearestFirst(d, v)) = heap.pop() {
            if d > distances[v as usize] {
                continue;
            }
            for &w in self.one_ring(v) {
                let next = d + positions[v as usize].distance(positions[w as usize]);
                if next < distances[w as usize] && next <= limit {
                    distances[w as usize] = next;
                    heap.push(NearestFirst(next, w));
                }
            }
        }
        distances
    }

    /// Number of edges with exactly one incident face.
    pub fn boundary_edge_count(&self) -> usize {
        self.edge_faces.iter().filter(|f| f.len() == 1).count()
    }

    /// True when every edge has exactly two faces: no boundary, nothing non-manifold.
    pub fn is_closed(&self) -> bool {
        !self.edge_faces.is_empty() && self.edge_faces.iter().all(|f| f.len() == 2)
    }
}

fn one_rings(vertex_count: usize, edges: &[[u32; 2]]) -> (Vec<u32>, Vec<u32>) {
    let mut degree = vec![0u32; vertex_count + 1];
    for [a, b] in edges {
        degree[*a as usize] += 1;
        degree[*b as usize] += 1;
    }
    let mut offsets = vec![0u32; vertex_count + 1];
    for v in 0..vertex_count {
        offsets[v + 1] = offsets[v] + degree[v];
    }
    let mut fill = offsets.clone();
    let mut neighbors = vec![0u32; offsets[vertex_count] as usize];
    for [a, b] in edges {
        neighbors[fill[*a as usize] as usize] = *b;
        fill[*a as usize] += 1;
        neighbors[fill[*b as usize] as usize] = *a;
        fill[*b as usize] += 1;
    }
    for v in 0..vertex_count {
        neighbors[offsets[v] as usize..offsets[v + 1] as usize].sort_unstable();
    }
    (offsets, neighbors)
}

/// Orders the boundary half-edges (those of single-face edges, in their face's direction) into cycles.
fn boundary_loops(mesh: &Mesh, triangle_edges: &[[u32; 3]], edge_faces: &[Vec<u32>]) -> Vec<Vec<u32>> {
    // Outgoing boundary half-edges per start vertex; a non-manifold vertex may have several.
    let mut outgoing: HashMap<u32, Vec<u32>> = HashMap::new();
    for (f, tri) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            let e = triangle_edges[f][k];
            if e != u32::MAX && edge_faces[e as usize].len() == 1 {
                outgoing.entry(tri[k]).or_default().push(tri[(k + 1) % 3]);
            }
        }
    }
    let mut starts: Vec<u32> = outgoing.keys().copied().collect();
    starts.sort_unstable();
    let mut loops = Vec::new();
    for start in starts {
        while let Some(mut next) = outgoing.get_mut(&start).and_then(|targets| targets.pop()) {
            let mut cycle = vec![start];
            while next != start {
                cycle.push(next);
                match outgoing.get_mut(&next).and_then(|targets| targets.pop()) {
                    Some(after) => next = after,
                    None => break, // an open chain (inconsistent orientation): keep what was walked
                }
                if cycle.len() > mesh.vertex_count() {
                    break;
                }
            }
            loops.push(cycle);
        }
    }
    loops
}

/// Union-find over vertices joined by faces; component ids numbered by first face.
fn components(mesh: &Mesh, vertex_count: usize) -> (Vec<u32>, Vec<u32>, usize) {
    let mut parent: Vec<u32> = (0..vertex_count as u32).collect();
    fn find(parent: &mut [u32], mut v: u32) -> u32 {
        while parent[v as usize] != v {
            let grand = parent[parent[v as usize] as usize];
            parent[v as usize] = grand;
            v = grand;
        }
        v
    }
    for tri in &mesh.triangles {
        let root = find(&mut parent, tri[0]);
        for &v in &tri[1..] {
            let r = find(&mut parent, v);
            if r != root {
                parent[r as usize] = root;
            }
        }
    }
    let mut id_of_root: HashMap<u32, u32> = HashMap::new();
    let mut face_component = Vec::with_capacity(mesh.triangle_count());
    let mut vertex_component = vec![u32::MAX; vertex_count];
    for tri in &mesh.triangles {
        let root = find(&mut parent, tri[0]);
        let next_id = id_of_root.len() as u32;
        let id = *id_of_root.entry(root).or_insert(next_id);
        face_component.push(id);
        for &v in tri {
            vertex_component[v as usize] = id;
        }
    }
    let count = id_of_root.len();
    (face_component, vertex_component, count)
}
