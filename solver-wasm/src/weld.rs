//! Welding a file's vertices by position into one topological vertex per place.
//!
//! Exporters split vertices wherever a UV seam or a hard normal runs (the shipped Fox has 1,728 file
//! vertices for 290 places); every topological query (boundaries, one-rings, geodesics) needs them
//! joined. Two file vertices weld when they lie within `WELD_TOLERANCE_RELATIVE` of the bounding-box
//! diagonal, found through a hash grid of that cell size (27 neighbouring cells per lookup), so the
//! result does not depend on the mesh's units. Vertices are numbered in the order the file first
//! defines them, and file vertices that no face uses are dropped (with a warning).
//!
//! UV wedges: each distinct (welded vertex, UV value) pair becomes one wedge, so a vertex on a seam
//! has one wedge per side and a render vertex is exactly a wedge.

use std::collections::HashMap;

use glam::{DVec2, DVec3};

use crate::error::{Error, Result};
use crate::mesh::{bounding_box, Mesh, RawMesh, WELD_TOLERANCE_RELATIVE};

/// Welds `raw` into a `Mesh` named `name`.
///
/// # Errors
/// `Error::Input` when the file has no triangles, an index is out of range, or a used vertex has a
/// non-finite coordinate (named by its file index).
pub fn weld(raw: RawMesh, name: &str) -> Result<Mesh> {
    let RawMesh { positions, uvs, corner_positions, corner_uvs, texture, material_name, mut warnings } = raw;
    if corner_positions.is_empty() || corner_positions.len() % 3 != 0 {
        return Err(Error::input(format!("{name}: the file holds no triangles")));
    }
    let used = used_file_vertices(&positions, &corner_positions, name)?;
    if !corner_uvs.is_empty() {
        if corner_uvs.len() != corner_positions.len() {
            return Err(Error::internal(format!("{name}: {} UV corners for {} corners", corner_uvs.len(), corner_positions.len())));
        }
        if let Some(&bad) = corner_uvs.iter().find(|&&u| u as usize >= uvs.len()) {
            return Err(Error::input(format!("{name}: a corner refers to texture coordinate {bad}, but there are {}", uvs.len())));
        }
        if let Some(bad) = uvs.iter().position(|uv| !uv.is_finite()) {
            return Err(Error::input(format!("{name}: texture coordinate {bad} is not finite: {:?}", uvs[bad])));
        }
    }

    let used_positions: Vec<DVec3> = used.iter().enumerate().filter(|(_, &u)| u).map(|(i, _)| positions[i]).collect();
    let (lo, hi) = bounding_box(&used_positions);
    let tolerance = WELD_TOLERANCE_RELATIVE * (hi - lo).length();

    let mut file_vertex_to_vertex = vec![u32::MAX; positions.len()];
    let mut welded: Vec<DVec3> = Vec::with_capacity(used_positions.len());
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    let cell_of = |p: DVec3| -> [i64; 3] {
        if tolerance > 0.0 {
            let c = (p - lo) / tolerance;
            [c.x.floor() as i64, c.y.floor() as i64, c.z.floor() as i64]
        } else {
            [0, 0, 0]
        }
    };
    for (file_index, p) in positions.iter().enumerate() {
        if !used[file_index] {
            continue;
        }
        let cell = cell_of(*p);
        let mut found = None;
        'search: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(candidates) = grid.get(&[cell[0] + dx, cell[1] + dy, cell[2] + dz]) {
                        if let Some(&v) = candidates.iter().find(|&&v| welded[v as usize].distance(*p) <= tolerance) {
                            found = Some(v);
                            break 'search;
                        }
                    }
                }
            }
        }
        let vertex = found.unwrap_or_else(|| {
            let v = welded.len() as u32;
            welded.push(*p);
            grid.entry(cell).or_default().push(v);
            v
        });
        file_vertex_to_vertex[file_index] = vertex;
    }
    let unused = used.iter().filter(|&&u| !u).count();
    if unused > 0 {
        warnings.push(format!("{name}: {unused} vertices are not used by any face and were dropped"));
    }

    let triangles: Vec<[u32; 3]> =
        corner_positions.chunks_exact(3).map(|c| [file_vertex_to_vertex[c[0] as usize], file_vertex_to_vertex[c[1] as usize], file_vertex_to_vertex[c[2] as usize]]).collect();
    let degenerate = triangles.iter().filter(|t| t[0] == t[1] || t[1] == t[2] || t[0] == t[2]).count();
    if degenerate > 0 {
        warnings.push(format!("{name}: {degenerate} triangles have two corners at the same place (kept, but they carry no area)"));
    }
    geometry_warnings(name, &welded, &triangles, (hi - lo).length(), &mut warnings);

    let (wedge_uvs, uv_vertex, triangle_uvs) = if corner_uvs.is_empty() { (Vec::new(), Vec::new(), Vec::new()) } else { wedges(&triangles, &corner_uvs, &uvs) };

    Ok(Mesh { name: name.to_owned(), positions: welded, triangles, uvs: wedge_uvs, uv_vertex, triangle_uvs, file_vertex_to_vertex, texture, material_name, warnings })
}

/// Notes what a modelling tool would flag: flat triangles, repeated faces, edges of more than two
/// triangles, vertices where separate fans meet, neighbours facing opposite ways, several parts are
/// fine (kept silent), and a mesh far from the origin (the viewer draws in 32-bit floats). The mesh
/// is kept as it is: SPEC section 3 promises the file's triangles, in order.
fn geometry_warnings(name: &str, positions: &[DVec3], triangles: &[[u32; 3]], diagonal: f64, warnings: &mut Vec<String>) {
    let proper = |t: &[u32; 3]| t[0] != t[1] && t[1] != t[2] && t[0] != t[2];
    let flat = triangles
        .iter()
        .filter(|t| proper(t))
        .filter(|t| {
            let [a, b, c] = t.map(|v| positions[v as usize]);
            (b - a).cross(c - a).length() <= 1e-12 * diagonal * diagonal
        })
        .count();
    if flat > 0 {
        warnings.push(format!("{name}: {flat} triangles have zero area (their corners lie on one line; kept, but they carry no area)"));
    }
    let mut faces: HashMap<[u32; 3], usize> = HashMap::new();
    for t in triangles.iter().filter(|t| proper(t)) {
        let mut key = *t;
        key.sort_unstable();
        *faces.entry(key).or_default() += 1;
    }
    let duplicates: usize = faces.values().map(|&n| n - 1).sum();
    if duplicates > 0 {
        warnings.push(format!("{name}: {duplicates} triangles repeat the corners of another triangle (duplicate faces; delete them in a modelling tool)"));
    }
    // Directed edges: an undirected edge with more than two triangles is non-manifold; one walked the
    // same way by both its triangles joins neighbours that face opposite ways.
    let mut directed: HashMap<(u32, u32), usize> = HashMap::new();
    for t in triangles.iter().filter(|t| proper(t)) {
        for k in 0..3 {
            *directed.entry((t[k], t[(k + 1) % 3])).or_default() += 1;
        }
    }
    let mut non_manifold = 0;
    let mut flipped = 0;
    for (&(a, b), &forward) in &directed {
        if a > b && directed.contains_key(&(b, a)) {
            continue; // counted from (b, a)
        }
        let backward = directed.get(&(b, a)).copied().unwrap_or(0);
        if forward + backward > 2 {
            non_manifold += 1;
        } else if forward == 2 || backward == 2 {
            flipped += 1;
        }
    }
    if non_manifold > 0 {
        warnings.push(format!("{name}: {non_manifold} edges are shared by more than two triangles (non-manifold edges; separate or merge those faces in a modelling tool)"));
    }
    if flipped > 0 {
        warnings.push(format!("{name}: {flipped} edges join triangles that face opposite ways (flipped faces; recalculate normals outside in a modelling tool)"));
    }
    let pinched = pinched_vertices(positions.len(), triangles);
    if pinched > 0 {
        warnings.push(format!("{name}: {pinched} vertices join parts that share no edge there (non-manifold vertices)"));
    }
    let center = positions.iter().copied().sum::<DVec3>() / positions.len().max(1) as f64;
    if diagonal > 0.0 && center.length() > 1e4 * diagonal {
        warnings.push(format!(
            "{name}: the mesh lies {:.3e} from the origin, {:.0} times its own size; the solver works in double precision but the viewer may draw it coarsely: move it near the origin",
            center.length(),
            center.length() / diagonal
        ));
    }
}

/// Vertices whose triangles form more than one fan (two cones touching at a tip).
fn pinched_vertices(vertex_count: usize, triangles: &[[u32; 3]]) -> usize {
    let mut incident: Vec<Vec<u32>> = vec![Vec::new(); vertex_count];
    for (f, t) in triangles.iter().enumerate() {
        if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
            for &v in t {
                incident[v as usize].push(f as u32);
            }
        }
    }
    let mut pinched = 0;
    for (v, faces) in incident.iter().enumerate() {
        if faces.len() < 2 || faces.len() > 64 {
            continue; // a vertex with very many faces is a pole; it is not worth the quadratic walk
        }
        // Union the vertex's faces that share an edge through it (a second common vertex).
        let mut parent: Vec<usize> = (0..faces.len()).collect();
        fn root(parent: &mut [usize], mut i: usize) -> usize {
            while parent[i] != i {
                parent[i] = parent[parent[i]];
                i = parent[i];
            }
            i
        }
        for i in 0..faces.len() {
            for j in i + 1..faces.len() {
                let (a, b) = (triangles[faces[i] as usize], triangles[faces[j] as usize]);
                let shared = a.iter().filter(|&&x| x as usize != v && b.contains(&x)).count();
                if shared > 0 {
                    let (ri, rj) = (root(&mut parent, i), root(&mut parent, j));
                    parent[ri] = rj;
                }
            }
        }
        let fans = (0..faces.len()).filter(|&i| root(&mut parent, i) == i).count();
        if fans > 1 {
            pinched += 1;
        }
    }
    pinched
}

/// Marks the file vertices that faces use, checking their indices and coordinates.
fn used_file_vertices(positions: &[DVec3], corner_positions: &[u32], name: &str) -> Result<Vec<bool>> {
    let mut used = vec![false; positions.len()];
    for (corner, &p) in corner_positions.iter().enumerate() {
        let Some(flag) = used.get_mut(p as usize) else {
            return Err(Error::input(format!("{name}: triangle {} refers to vertex {p}, but the file has {} vertices", corner / 3, positions.len())));
        };
        *flag = true;
    }
    if let Some(bad) = (0..positions.len()).find(|&i| used[i] && !positions[i].is_finite()) {
        return Err(Error::input(format!("{name}: vertex {bad} has a non-finite position {:?}", positions[bad])));
    }
    Ok(used)
}

/// One wedge per distinct (vertex, UV value); returns (wedge UVs, wedge vertex, per-triangle wedges).
fn wedges(triangles: &[[u32; 3]], corner_uvs: &[u32], uvs: &[DVec2]) -> (Vec<DVec2>, Vec<u32>, Vec<[u32; 3]>) {
    let mut index: HashMap<(u32, u64, u64), u32> = HashMap::new();
    let mut wedge_uvs = Vec::new();
    let mut uv_vertex = Vec::new();
    let mut triangle_uvs = Vec::with_capacity(triangles.len());
    for (f, tri) in triangles.iter().enumerate() {
        let mut corner_wedges = [0u32; 3];
        for k in 0..3 {
            let uv = uvs[corner_uvs[3 * f + k] as usize];
            let key = (tri[k], uv.x.to_bits(), uv.y.to_bits());
            corner_wedges[k] = *index.entry(key).or_insert_with(|| {
                wedge_uvs.push(uv);
                uv_vertex.push(tri[k]);
                (wedge_uvs.len() - 1) as u32
            });
        }
        triangle_uvs.push(corner_wedges);
    }
    (wedge_uvs, uv_vertex, triangle_uvs)
}
