//! Small meshes written as OBJ text for the robustness and property tests (`#[path]`-included by
//! tests/robustness.rs and tests/properties.rs; a folder, so cargo does not build it as a test).

use glam::DVec3;

/// A UV sphere's OBJ: `shape` maps each point of the unit sphere to its place; `rings` x `segments`
/// quads (split in two) between `latitudes` (0 = top, 1 = bottom; the whole range closes it with
/// two poles, a part of it leaves an open band with UVs when `uvs`).
pub fn sphere_obj(shape: &dyn Fn(DVec3) -> DVec3, rings: usize, segments: usize, latitudes: (f64, f64), uvs: bool) -> String {
    let mut text = String::new();
    let (lo, hi) = latitudes;
    let closed = lo <= 0.0 && hi >= 1.0;
    let mut index = Vec::new();
    if closed {
        let p = shape(DVec3::Y);
        text.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    let inner: Vec<f64> = if closed { (1..rings).map(|r| r as f64 / rings as f64).collect() } else { (0..=rings).map(|r| lo + (hi - lo) * r as f64 / rings as f64).collect() };
    for &t in &inner {
        let theta = std::f64::consts::PI * t;
        let mut row = Vec::new();
        for s in 0..segments {
            let phi = 2.0 * std::f64::consts::PI * s as f64 / segments as f64;
            let p = shape(DVec3::new(theta.sin() * phi.cos(), theta.cos(), theta.sin() * phi.sin()));
            text.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
            if uvs {
                text.push_str(&format!("vt {} {}\n", s as f64 / segments as f64, t));
            }
            row.push(if closed { 2 + row.len() + (index.len() * segments) } else { 1 + row.len() + index.len() * segments });
        }
        index.push(row);
    }
    let corner = |v: usize| if uvs { format!("{v}/{}", if closed { v - 1 } else { v }) } else { v.to_string() };
    for r in 0..index.len() - 1 {
        for s in 0..segments {
            let (a, b, c, d) = (index[r][s], index[r][(s + 1) % segments], index[r + 1][s], index[r + 1][(s + 1) % segments]);
            text.push_str(&format!("f {} {} {}\nf {} {} {}\n", corner(a), corner(c), corner(b), corner(b), corner(c), corner(d)));
        }
    }
    if closed {
        let bottom = 2 + index.len() * segments;
        let p = shape(-DVec3::Y);
        text.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
        for s in 0..segments {
            let (a, b) = (index[0][s], index[0][(s + 1) % segments]);
            let (c, d) = (index[index.len() - 1][s], index[index.len() - 1][(s + 1) % segments]);
            text.push_str(&format!("f 1 {a} {b}\nf {bottom} {d} {c}\n"));
        }
        assert!(!uvs, "closed spheres are written without UVs");
    }
    text
}
