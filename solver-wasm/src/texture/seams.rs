//! UV seams: the two half-edges of one 3D edge that lie on two different wedge pairs.

use std::collections::HashMap;

/// The UV seams of a mesh: pairs of half-edges (`3 * triangle + corner`) on the same 3D edge whose
/// wedges differ (edges with more than two sides, non-manifold, are left out).
pub fn seam_half_edges(triangles: &[[u32; 3]], triangle_uvs: &[[u32; 3]]) -> Vec<[usize; 2]> {
    let mut sides: HashMap<[u32; 2], Vec<(usize, [u32; 2])>> = HashMap::new();
    for (f, (tri, wedges)) in triangles.iter().zip(triangle_uvs).enumerate() {
        for k in 0..3 {
            let (i, j) = (tri[k], tri[(k + 1) % 3]);
            let (a, b) = (wedges[k], wedges[(k + 1) % 3]);
            sides.entry([i.min(j), i.max(j)]).or_default().push((3 * f + k, if i < j { [a, b] } else { [b, a] }));
        }
    }
    let mut seams: Vec<[usize; 2]> = sides.values().filter(|s| s.len() == 2 && s[0].1 != s[1].1).map(|s| [s[0].0.min(s[1].0), s[0].0.max(s[1].0)]).collect();
    seams.sort_unstable();
    seams
}
