//! The shortest path through a strip of faces unfolded into the plane: the funnel (string-pulling)
//! algorithm of Lee and Preparata (1984), in the "simple stupid funnel" form, O(portals). The strip
//! is given by its portals (the edges it crosses, left and right as seen walking it) between two
//! degenerate portals, the start and the end; `geodesic_path` unfolds strips and re-routes them.

use glam::DVec2;

pub(crate) const START_ID: u32 = u32::MAX - 1;
pub(crate) const END_ID: u32 = u32::MAX - 2;

#[derive(Debug, Clone, Copy)]
pub(crate) struct Portal {
    pub left: DVec2,
    pub right: DVec2,
    pub left_vertex: u32,
    pub right_vertex: u32,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Side {
    Left,
    Right,
}

/// A point of the funnel path: the portal it sits on and which end of it (None for the two ends).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bend {
    pub portal: usize,
    pub side: Option<Side>,
    pub point: DVec2,
}

pub(crate) fn cross(a: DVec2, b: DVec2) -> f64 {
    a.x * b.y - a.y * b.x
}

pub(crate) fn unsigned_angle(a: DVec2, b: DVec2) -> f64 {
    cross(a, b).abs().atan2(a.dot(b))
}

/// The shortest path through the portals (first and last degenerate: the two ends), by the funnel
/// algorithm: the ends and every portal end where the path bends, in order.
pub(crate) fn funnel(portals: &[Portal]) -> Vec<Bend> {
    let start = portals[0].left;
    let mut bends = vec![Bend { portal: 0, side: None, point: start }];
    let (mut apex, mut apex_id) = (start, START_ID);
    let mut apex_i: usize;
    let (mut left, mut left_id, mut left_i) = (start, START_ID, 0usize);
    let (mut right, mut right_id, mut right_i) = (start, START_ID, 0usize);
    let mut i = 1;
    while i < portals.len() {
        let p = portals[i];
        // Right side: does the portal's right end narrow the funnel?
        if cross(right - apex, p.right - apex) >= 0.0 {
            if right_id == apex_id || cross(left - apex, p.right - apex) < 0.0 {
                (right, right_id, right_i) = (p.right, p.right_vertex, i);
            } else {
                bends.push(Bend { portal: left_i, side: Some(Side::Left), point: left });
                (apex, apex_id, apex_i) = (left, left_id, left_i);
                (right, right_id, right_i) = (apex, apex_id, apex_i);
                i = apex_i + 1;
                continue;
            }
        }
        if cross(left - apex, p.left - apex) <= 0.0 {
            if left_id == apex_id || cross(right - apex, p.left - apex) > 0.0 {
                (left, left_id, left_i) = (p.left, p.left_vertex, i);
            } else {
                bends.push(Bend { portal: right_i, side: Some(Side::Right), point: right });
                (apex, apex_id, apex_i) = (right, right_id, right_i);
                (left, left_id, left_i) = (apex, apex_id, apex_i);
                i = apex_i + 1;
                continue;
            }
        }
        i += 1;
    }
    bends.push(Bend { portal: portals.len() - 1, side: None, point: portals[portals.len() - 1].left });
    bends
}
