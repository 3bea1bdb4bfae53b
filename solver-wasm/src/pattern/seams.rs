//! The seams between a pattern's panels: rim chains of two panels (or of one, a chart's own cut or a
//! dart's legs) that are the same garment edges, each labelled `A` / `A'`; and the openings, rim
//! chains that sew to nothing (see the top note of `pattern/mod.rs`).

use std::collections::{HashMap, HashSet};

use super::{Panel, Seam, SeamSide};

/// The seams between panels and the openings (rim chains that sew to nothing).
pub(super) fn seams(panels: &[Panel]) -> (Vec<Seam>, Vec<(usize, Vec<u32>, f64)>) {
    // each rim edge by its garment vertices: which panel edges it is
    let mut by_edge: HashMap<(u32, u32), Vec<(usize, u32, u32)>> = HashMap::new();
    for (p, panel) in panels.iter().enumerate() {
        for rim in &panel.rims {
            for k in 0..rim.len() {
                let (a, b) = (rim[k], rim[(k + 1) % rim.len()]);
                let (ga, gb) = (panel.vertices[a as usize], panel.vertices[b as usize]);
                by_edge.entry((ga.min(gb), ga.max(gb))).or_default().push((p, a, b));
            }
        }
    }
    // walk each rim: runs of consecutive edges that sew to the same other panel (or to nothing)
    let mut seams: Vec<Seam> = Vec::new();
    let mut openings = Vec::new();
    let mut done: HashSet<(usize, u32, u32)> = HashSet::new();
    for (p, panel) in panels.iter().enumerate() {
        for rim in &panel.rims {
            let m = rim.len();
            let partner = |k: usize| -> Option<(usize, u32, u32)> {
                let (a, b) = (rim[k], rim[(k + 1) % m]);
                let (ga, gb) = (panel.vertices[a as usize], panel.vertices[b as usize]);
                by_edge[&(ga.min(gb), ga.max(gb))].iter().copied().find(|&(q, c, d)| !(q == p && c == a && d == b))
            };
            let kind = |k: usize| partner(k).map(|(q, _, _)| q);
            // a run ends where the partner panel changes, at a dart's point (where the rim turns back
            // along the edges it came by: the edge before sews to this one), and where the partner's
            // edges do not follow on (a dart's mouth on the partner's side)
            let begins = |k: usize| {
                let before = (k + m - 1) % m;
                let (here, there) = (partner(k), partner(before));
                let apart = matches!((here, there), (Some((_, _, d)), Some((_, c, _))) if c != d);
                kind(k) != kind(before) || there == Some((p, rim[k], rim[(k + 1) % m])) || apart
            };
            // start the walk where a run begins, so that no run is split at the loop's start
            let start = (0..m).find(|&k| begins(k)).unwrap_or(0);
            let mut k = 0;
            while k < m {
                let first = (start + k) % m;
                let this = kind(first);
                let mut run = vec![rim[first]];
                let mut edges = Vec::new();
                while k < m && kind((start + k) % m) == this && (edges.is_empty() || !begins((start + k) % m)) {
                    let e = (start + k) % m;
                    run.push(rim[(e + 1) % m]);
                    edges.push(e);
                    k += 1;
                }
                let length: f64 = run.windows(2).map(|w| panel.flat[w[0] as usize].distance(panel.flat[w[1] as usize])).sum();
                match this {
                    None => openings.push((p, run, length)),
                    Some(q) => {
                        if done.contains(&(p, rim[edges[0]], rim[(edges[0] + 1) % m])) {
                            continue;
                        }
                        // the partner's chain: the partner edges of this run, in the partner's order
                        let partner_edges: Vec<(usize, u32, u32)> = edges.iter().filter_map(|&e| partner(e)).collect();
                        for &(q2, c, d) in &partner_edges {
                            done.insert((q2, c, d));
                        }
                        for &e in &edges {
                            done.insert((p, rim[e], rim[(e + 1) % m]));
                        }
                        let mut chain: Vec<u32> = partner_edges.iter().rev().flat_map(|&(_, c, d)| [c, d]).collect();
                        chain.dedup();
                        let other = &panels[q];
                        let other_length: f64 = partner_edges.iter().map(|&(_, c, d)| other.flat[c as usize].distance(other.flat[d as usize])).sum();
                        let label = seam_label(seams.len());
                        seams.push(Seam { label, sides: [SeamSide { panel: p, chain: run, length }, SeamSide { panel: q, chain, length: other_length }] });
                    }
                }
            }
        }
    }
    (seams, openings)
}

/// A, B, ..., Z, AA, AB, ...
fn seam_label(k: usize) -> String {
    let letters = b"ABCDEFGHIJKLMNOPQRSTUVWXYZ";
    if k < 26 {
        (letters[k] as char).to_string()
    } else {
        format!("{}{}", letters[k / 26 - 1] as char, letters[k % 26] as char)
    }
}
