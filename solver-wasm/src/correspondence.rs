//! The correspondence: the source body deformed into the shape of the target body (Sumner and Popovic
//! 2004, section 5, as the paper uses it), with the refinements that keep its surface intact.
//!
//! Unknowns are the `#V` vertices and `#F` fourth vertices of the source body (`deformation_gradient`).
//! Energy: `w_s sum_adjacent ||T_i - T_j||^2 + w_i sum_j ||T_j - I||^2 + w_c (closest-point terms)`, with
//! the markers as hard constraints. Plain SP04 (vertex-to-vertex closest points, weight raised to 5000)
//! crumples a human pulled onto a cow (the issue measured 25% flipped triangles and 21x the area). What
//! this file does instead, each for a measured reason:
//! - Similarity pre-alignment: the source is first brought into the target's frame and units by the
//!   least-squares similarity of the marker pairs (Umeyama), and everything is solved in coordinates
//!   where the target has unit size (its centroid at the origin, twice its radius 1), so the weights
//!   mean the same for a cow in metres, a fox in centimetres, in any orientation, and the identity term
//!   does not fight a change of units.
//! - Closest points on the surface (BVH), not on vertices, accepted only when the target face's normal
//!   is within about 72 degrees of the deformed vertex normal (`match_normal_cosine`; the paper's 90
//!   degrees let more of a thin part's sides match a surface turned away from them) and the point is
//!   within `max_match_distance`: an arm never snaps to the far side of a leg.
//! - A reverse term (target vertex to its closest compatible point on the deformed source, a barycentric
//!   row within the existing sparsity pattern): without it nothing pulls the source over parts of the
//!   target it does not yet cover, and the covered parts bunch up instead.
//! - A guarded schedule (after Amberg et al. 2007's decreasing stiffness): the closest-point weight is
//!   raised step by step relative to the smoothness, each step iterating the matches; a step that raises
//!   the share of collapsed triangles above `max_collapsed_share` is undone and the schedule stops there,
//!   so the closest-point term never crushes triangles.
//! - Precompute once per pair: the sparsity pattern never changes (closest-point terms touch only the
//!   diagonal and the corners of one face, already coupled by the gradient rows), so the sparse
//!   Cholesky is analysed once; each weight step costs one numeric factorization, and its repeat
//!   rounds a few PCG iterations preconditioned by that factor.

pub mod crease_repair;
pub mod fold_relaxation;
pub(crate) mod foldover_free;
pub mod marker_edit;
pub mod surface_untangle;

use glam::{DMat3, DVec3};
use nalgebra_sparse::CsrMatrix;
use serde::{Deserialize, Serialize};

use crate::bvh::{Bvh, ClosestPoint};
use crate::deformation_gradient::{deformation_gradient_operator, edge_adjacent_triangle_pairs, gradient_targets, positions_with_fourth_vertices, smoothness_operator};
use crate::error::{Error, Result};
use crate::mesh::{triangle_area, vertex_normals, Mesh};
use crate::pcg::{PcgOptions, SpdSolver};
use crate::preconditioner::{CholeskyLayout, Preconditioner, SparseCholesky};
use crate::similarity::{fit_similarity, Similarity};
use crate::solve_context::SolveContext;
use crate::sparse::{linear_combination, normal_matrix, normal_rhs, FixedSplit, Triplets};
use crate::topology::Topology;
use crease_repair::{repair_creases, CreaseRepair, CreaseRepairOptions};
use fold_relaxation::{foldedness, relax_folds, smoothstep, untangle, FoldRelaxation, FoldRelaxationOptions, Untangling};
use marker_edit::{MarkerEdit, WorkFrame};
use surface_untangle::{untangle_on_surface, SurfaceUntangleOptions, SurfaceUntangling};

/// Relative residual of the schedule's solves (PCG preconditioned by the step's Cholesky factor).
/// The matches are yes-or-no decisions on the solution (a normal within `match_normal_cosine`, the
/// closest accepted face). Solved in the target's own frame, 1e-8 let moving, turning and scaling the
/// target tip a few of them (tests/it/transfer_invariance.rs: the shirt on the cow moved by 3.7e-3 D), so
/// the tolerance was 1e-12; in the work frame, which is the same for every frame of the target (see
/// `correspondence`), 1e-8 passes too (1.8e-7 D). 1e-10 is kept for the figures: on the presets 1e-8
/// left the fox 8 of its 751 triangles under the shirt flipped in wasm (1.07%) where 1e-10 leaves 7
/// (0.93%; natively 6), for a few PCG iterations more over the schedule.
const SOLVE_TOLERANCE: f64 = 1e-10;

/// A marker farther than this share of its body's diagonal from the surface is off the mesh (the
/// job's markers are snapped within it before a run; a preview's moved targets are held to it).
pub const MARKER_SNAP_RELATIVE: f64 = 0.05;

/// The layout of the schedule's Cholesky factor. In wasm faer's supernodal layout runs scalar dense
/// kernels and sends small blocks through a generic product, so the simplicial one is used: measured
/// on the shirt-to-cow preset in Node, the two alternating on a quiet machine, the triangular solves
/// 0.52-0.58 -> 0.35-0.36 s over the schedule, the factorizations 0.68-0.77 -> 0.65-0.74 s, the
/// correspondence 2.67-2.84 -> 2.42-2.59 s. Natively (SIMD kernels) the simplicial factorizations
/// take twice as long (0.35 -> 0.70 s), so there faer chooses. The other systems keep faer's choice
/// everywhere: they are smaller, and the texture stage's iteration counts were measured with it.
#[cfg(target_arch = "wasm32")]
const FACTOR_LAYOUT: CholeskyLayout = CholeskyLayout::Simplicial;
#[cfg(not(target_arch = "wasm32"))]
const FACTOR_LAYOUT: CholeskyLayout = CholeskyLayout::Chosen;

/// Largest patch size of a crease repair pass, in rings (a patch of 16 rings is a body part).
const MAX_CREASE_RINGS: usize = 16;

/// A marker pair: a source-body vertex and the target position it must reach.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    pub source_vertex: u32,
    pub target: DVec3,
}

/// Weights and schedule; defaults documented per field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CorrespondenceOptions {
    /// Smoothness between adjacent triangles' gradients. Default 1.0 (SP04).
    pub smoothness_weight: f64,
    /// Gradient toward the identity. Default 0.001 (SP04).
    pub identity_weight: f64,
    /// The closest-point weights, step by step. Default [1, 10, 100, 1000] (SP04's schedule, which goes
    /// on to 5000; the guard below usually ends it earlier).
    pub closest_point_weights: Vec<f64>,
    /// Match-and-solve rounds per weight. Default 2.
    pub iterations_per_step: usize,
    /// Reverse (target to source) term weight relative to the forward one, per vertex count. Default 0.5.
    pub reverse_weight: f64,
    /// A closest-point match is accepted only where the cosine between the deformed vertex normal and
    /// the target face's normal exceeds this. Default 0.3 (within about 72 degrees): measured on the
    /// presets against 0 (the paper's 90 degrees), the trousers on the cow had 1.7% of the body under
    /// them flipped instead of 3.0%, the fox 12.8% of its whole body instead of 15.3%.
    pub match_normal_cosine: f64,
    /// Matches farther than this share of the target's size (twice its radius) are rejected. Default 0.1.
    pub max_match_distance: f64,
    /// A step that leaves more collapsed triangles (area below 1% of their rest area, scaled by the
    /// total area ratio) than this share, and more than the step before, is undone. Default 0.01.
    pub max_collapsed_share: f64,
    /// Sweeps of fold relaxation after the schedule (`fold_relaxation`); 0 turns it off (and the
    /// untangling with it). Default 15 (30 before the untangling followed it: with the untangling, 15
    /// left fewer triangles flipped on every preset).
    pub fold_relaxation_sweeps: usize,
    /// Most sweeps of untangling after the relaxation (`fold_relaxation::untangle`); 0 turns it off.
    /// Default 40 (the presets settle in 20 to 40).
    pub untangle_sweeps: usize,
    /// Rings of vertices around the triangles still flipped after the untangling that the untangling
    /// on the target's surface (`surface_untangle`) moves with them; 0 turns it off. Default 0 (off):
    /// on the zoo 2 rings left 19 of 35 cases' folds under the shirt within 1% (4 without it) but 22
    /// cases' openings within 1.5 (28 without) and doubled the correspondence's time; the fox preset's
    /// sleeve opening went 1.12 -> 5.07 (the figures are in `surface_untangle`'s note).
    pub surface_untangle_rings: usize,
    /// The most a vertex may slide in that pass, in mean rest edges of its part; absent: no bound.
    pub surface_untangle_max_slide: Option<f64>,
    /// Patch sizes of the crease repair after the untangling (`crease_repair`), in rings around the
    /// flipped triangles, one pass each; empty turns it off. Default empty (off): on the zoo [2, 4]
    /// left as many cases within the bounds as without it and took twice as long (the figures
    /// are in `crease_repair`'s note).
    pub crease_repair_rings: Vec<usize>,
}

impl Default for CorrespondenceOptions {
    fn default() -> Self {
        Self {
            smoothness_weight: 1.0,
            identity_weight: 0.001,
            closest_point_weights: vec![1.0, 10.0, 100.0, 1000.0],
            iterations_per_step: 2,
            reverse_weight: 0.5,
            match_normal_cosine: 0.3,
            max_match_distance: 0.1,
            max_collapsed_share: 0.01,
            fold_relaxation_sweeps: 15,
            untangle_sweeps: 40,
            surface_untangle_rings: 0,
            surface_untangle_max_slide: None,
            crease_repair_rings: Vec::new(),
        }
    }
}

impl CorrespondenceOptions {
    /// `Err` names the first key out of range and what it takes (the job reports it as
    /// `options.correspondence.<key> ...`).
    pub fn check(&self) -> std::result::Result<(), String> {
        let non_negative = [
            ("smoothness_weight", self.smoothness_weight),
            ("identity_weight", self.identity_weight),
            ("reverse_weight", self.reverse_weight),
            ("max_collapsed_share", self.max_collapsed_share),
        ];
        for (key, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(format!("{key} is {value}: it takes a finite number >= 0"));
            }
        }
        if !(self.smoothness_weight > 0.0) {
            return Err("smoothness_weight is 0: the smoothness term is what holds the body together; give it a weight > 0".into());
        }
        if let Some(w) = self.closest_point_weights.iter().find(|w| !(w.is_finite() && **w > 0.0)) {
            return Err(format!("closest_point_weights has {w}: each step's weight must be a finite number > 0"));
        }
        if !(self.match_normal_cosine.is_finite() && (-1.0..1.0).contains(&self.match_normal_cosine)) {
            return Err(format!("match_normal_cosine is {}: it takes a cosine from -1 up to (not including) 1", self.match_normal_cosine));
        }
        if !(self.max_match_distance.is_finite() && self.max_match_distance > 0.0) {
            return Err(format!("max_match_distance is {}: it takes a share of the target's size > 0", self.max_match_distance));
        }
        if self.surface_untangle_rings > MAX_CREASE_RINGS {
            return Err(format!("surface_untangle_rings is {}: it takes a region size from 0 (off) to {MAX_CREASE_RINGS} rings", self.surface_untangle_rings));
        }
        if let Some(s) = self.surface_untangle_max_slide.filter(|s| !(s.is_finite() && *s > 0.0)) {
            return Err(format!("surface_untangle_max_slide is {s}: it takes a number of edges > 0 (leave it out for no bound)"));
        }
        if let Some(r) = self.crease_repair_rings.iter().find(|&&r| r > MAX_CREASE_RINGS) {
            return Err(format!("crease_repair_rings has {r}: each pass takes a patch size from 0 to {MAX_CREASE_RINGS} rings"));
        }
        Ok(())
    }
}

/// The SPEC section 5 correspondence figures.
#[derive(Debug, Clone, PartialEq, Serialize, Default)]
pub struct CorrespondenceFigures {
    /// Largest marker distance over the target diagonal `D`.
    pub marker_residual_max: f64,
    pub distance_mean: f64,
    pub distance_p95: f64,
    /// Share of triangles flipped (normal more than 90 degrees from the target's) or collapsed.
    pub flipped_triangles: f64,
    pub area_ratio: f64,
}

/// What one step of the schedule did. (The flip and distance figures need a closest-point query per
/// triangle and vertex, as dear as the step's terms, so they are measured once, on the result.)
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StepReport {
    pub closest_point_weight: f64,
    pub collapsed_share: f64,
    pub accepted: bool,
    pub pcg_iterations: usize,
    /// Largest final relative residual of the three coordinate solves.
    pub relative_residual: f64,
}

/// The deformed source body and how it was reached.
#[derive(Debug, Clone)]
pub struct Correspondence {
    /// #V source-body vertices in the target's shape (target coordinates).
    pub positions: Vec<DVec3>,
    /// Per triangle: flipped or collapsed against the target (for `flipped_under_garments`).
    pub flipped: Vec<bool>,
    pub figures: CorrespondenceFigures,
    pub steps: Vec<StepReport>,
    /// The similarity that pre-aligned the source.
    pub alignment: Similarity,
    /// What the fold relaxation after the schedule did.
    pub relaxation: FoldRelaxation,
    /// What the untangling after the relaxation did.
    pub untangling: Untangling,
    /// What the untangling on the target's surface did.
    pub surface_untangling: SurfaceUntangling,
    /// What the crease repair after the untangling did.
    pub crease_repair: CreaseRepair,
    /// Where the time went, in milliseconds of the clock given.
    pub phases_ms: Phases,
}

/// The correspondence's time by phase (milliseconds), for the report and the benchmark.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Phases {
    /// Alignment, operators and normal matrices, BVH of the target.
    pub setup: f64,
    /// Closest-point terms (forward and reverse queries) of every round.
    pub matches: f64,
    /// Numeric Cholesky factorizations.
    pub factorizations: f64,
    /// Triangular solves (three right-hand sides a round).
    pub solves: f64,
    /// `fold_relaxation::relax_folds`.
    pub fold_relaxation: f64,
    /// `fold_relaxation::untangle`.
    pub untangling: f64,
    /// `surface_untangle::untangle_on_surface`.
    pub surface_untangling: f64,
    /// `crease_repair::repair_creases`.
    pub crease_repair: f64,
    /// The SPEC section 5 figures of the result.
    pub evaluation: f64,
}

/// The last correspondence computed, with the key of what it was computed from: a second garment on
/// the same pair (another job of a wardrobe in `batch`, the trousers after the shirt in the app)
/// skips the solve. Owned by what runs transfers one after another (`transfer::TransferSession`: the
/// app's transfer worker, a batch worker), one entry: the deformed body and its flags, a few hundred
/// kilobytes.
#[derive(Default)]
pub struct CorrespondenceCache {
    last: Option<(u64, Correspondence, Option<std::rc::Rc<MarkerEdit>>)>,
    /// Whether each correspondence keeps what previews of its markers' moves need (`marker_edit`).
    pub keep_for_edits: bool,
}

impl CorrespondenceCache {
    /// `correspondence`, or the remembered one when the source body, target body, markers, options
    /// and the context's backend are those it was computed from. Returns whether it came from here.
    ///
    /// # Errors
    /// As `correspondence`.
    pub fn get_or_compute(
        &mut self,
        source: &Mesh,
        target: &Mesh,
        markers: &[Marker],
        options: &CorrespondenceOptions,
        context: &SolveContext,
        now_ms: &dyn Fn() -> f64,
    ) -> Result<(Correspondence, bool)> {
        let key = correspondence_key(source, target, markers, options, context);
        if let Some((_, hit, edit)) = self.last.as_ref().filter(|(k, _, _)| *k == key) {
            if edit.is_some() || !self.keep_for_edits {
                return Ok((hit.clone(), true));
            }
        }
        let (fresh, edit) = correspondence_kept(source, target, markers, options, context, now_ms, self.keep_for_edits)?;
        self.last = Some((key, fresh.clone(), edit.map(std::rc::Rc::new)));
        Ok((fresh, false))
    }

    /// What previews of the last correspondence's marker moves need, where it was kept.
    pub fn last_edit(&self) -> Option<std::rc::Rc<MarkerEdit>> {
        self.last.as_ref().and_then(|(_, _, edit)| edit.clone())
    }

    /// Forgets the remembered correspondence (the benchmark times the solve itself; a user never
    /// needs this: the key covers everything the result depends on).
    pub fn clear(&mut self) {
        self.last = None;
    }
}

/// A hash of everything the correspondence depends on (bit patterns of the positions, the
/// triangles, the markers and the options) and where its solves run (the GPU's answer differs from
/// the CPU's within the solves' tolerance).
fn correspondence_key(source: &Mesh, target: &Mesh, markers: &[Marker], options: &CorrespondenceOptions, context: &SolveContext) -> u64 {
    use std::hash::{Hash, Hasher};
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for mesh in [source, target] {
        mesh.positions.len().hash(&mut h);
        for p in &mesh.positions {
            p.to_array().map(f64::to_bits).hash(&mut h);
        }
        mesh.triangles.hash(&mut h);
    }
    for m in markers {
        m.source_vertex.hash(&mut h);
        m.target.to_array().map(f64::to_bits).hash(&mut h);
    }
    serde_json::to_string(options).unwrap_or_default().hash(&mut h);
    context.routes().hash(&mut h); // a GPU route's solves differ from the CPU's within tolerance
    h.finish()
}

/// Snaps marker source positions to their nearest source vertex (SPEC section 2).
pub fn snap_to_vertex(source: &Mesh, bvh: &Bvh, position: DVec3) -> Option<u32> {
    bvh.closest_point(position).map(|hit| hit.point.nearest_vertex(source))
}

/// Deforms `source` into the shape of `target` through the `markers`.
///
/// # Errors
/// `Error::Input` for fewer than 3 markers, two markers on one source vertex, markers on one line, or
/// a source triangle of zero area; solver errors as `SpdSolver`.
pub fn correspondence(
    source: &Mesh,
    target: &Mesh,
    markers: &[Marker],
    options: &CorrespondenceOptions,
    context: &SolveContext,
    now_ms: &dyn Fn() -> f64,
) -> Result<Correspondence> {
    Ok(correspondence_kept(source, target, markers, options, context, now_ms, false)?.0)
}

/// `correspondence`, and with `keep_for_edits` what previews of its markers' moves need
/// (`marker_edit`: the markers-only system's factor, cloned after its solve, and the work frame).
///
/// # Errors
/// As `correspondence`.
pub fn correspondence_kept(
    source: &Mesh,
    target: &Mesh,
    markers: &[Marker],
    options: &CorrespondenceOptions,
    context: &SolveContext,
    now_ms: &dyn Fn() -> f64,
    keep_for_edits: bool,
) -> Result<(Correspondence, Option<MarkerEdit>)> {
    check_markers(source, markers)?;
    let mut phases = Phases::default();
    let mut mark = now_ms();
    let mut lap = |slot: &mut f64| {
        let t = now_ms();
        *slot += t - mark;
        mark = t;
    };
    let alignment = fit_similarity(&markers.iter().map(|m| source.positions[m.source_vertex as usize]).collect::<Vec<_>>(), &markers.iter().map(|m| m.target).collect::<Vec<_>>())?;
    // Work coordinates: the target's vertex centroid at the origin and twice its largest distance from
    // it as the unit. Unlike the bounding box, both are unchanged when the target is rotated, so the
    // weights mean the same in any orientation and units.
    let centre = target.positions.iter().sum::<DVec3>() / target.vertex_count().max(1) as f64;
    let unit = 2.0 * target.positions.iter().map(|p| p.distance(centre)).fold(0.0, f64::max);
    if !(unit > 0.0) {
        return Err(Error::input(format!("{}: the target body has no extent", target.name)));
    }
    // SPEC section 5 reports distances over the bounding-box diagonal D.
    let work_to_d = unit / target.diagonal().max(f64::MIN_POSITIVE);
    // And turned back by the alignment's rotation: the target is worked on in the source's
    // orientation. Turning the target turns the alignment with it, so the work problem is the same
    // to round-off in every frame, and the match decisions (a normal's cosine, a closest face) no
    // longer hang on how far the solves were converged in that frame, only on round-off (measured on
    // the cow preset, turned, scaled by 100 and moved: the shirt within 1.8e-7 D at tolerances 1e-8
    // and 1e-10, where the target's own frame at 1e-8 gave 3.7e-3 D; the deformed body, whose
    // crumpled hands amplify round-off, within 1.9e-5 D).
    let turn_back = alignment.rotation.transpose();
    let to_work = |p: DVec3| turn_back * ((p - centre) / unit);
    let rest: Vec<DVec3> = source.positions.iter().map(|&p| to_work(alignment.apply(p))).collect();
    let work_target = Mesh { positions: target.positions.iter().map(|&p| to_work(p)).collect(), ..target.clone() };
    let target_bvh = Bvh::new(&work_target);
    let target_normals = work_target.face_normals();
    let target_vertex_normals = work_target.vertex_normals();

    let n = source.vertex_count();
    let g = deformation_gradient_operator(&rest, &source.triangles)?;
    let unknowns = g.ncols();
    let smooth = smoothness_operator(&g, &edge_adjacent_triangle_pairs(&source.triangles))?;
    let base = linear_combination(options.smoothness_weight, &normal_matrix(&smooth, None)?, options.identity_weight, &normal_matrix(&g, None)?)?;
    let identity = gradient_targets(&vec![DMat3::IDENTITY; source.triangle_count()]);
    let base_rhs: Vec<Vec<f64>> = identity.iter().map(|b| normal_rhs(&g, None, b).map(|r| r.iter().map(|v| v * options.identity_weight).collect())).collect::<Result<_>>()?;
    let fixed: Vec<usize> = markers.iter().map(|m| m.source_vertex as usize).collect();
    let fixed_values: [Vec<f64>; 3] = std::array::from_fn(|r| markers.iter().map(|m| to_work(m.target)[r]).collect());

    let rest_areas: Vec<f64> = (0..source.triangle_count()).map(|f| triangle_area(source.triangles[f].map(|v| rest[v as usize]))).collect();
    let target_area = work_target.total_area();

    // Step 0: markers only.
    let mut x = positions_with_fourth_vertices(&rest, &source.triangles)?;
    let mut system = System::new(&base, &fixed)?;
    let mut steps = Vec::new();
    lap(&mut phases.setup);
    let (iterations, relative_residual) = system.solve(&Triplets::new(unknowns, unknowns), &base_rhs, &fixed_values, &mut x, true, context, &mut phases, &mut lap)?;
    let mut state = area_check(&x[..n], source, &rest_areas);
    steps.push(StepReport { closest_point_weight: 0.0, collapsed_share: state.collapsed_share, accepted: true, pcg_iterations: iterations, relative_residual });
    // The markers-only system is what a marker move's preview solves, on a region (`marker_edit`).
    let edit_base = keep_for_edits.then(|| base.clone());

    // The faces each forward and reverse query matched last round: the next round's queries start there.
    let mut hints = MatchHints { forward: vec![u32::MAX; n], reverse: vec![u32::MAX; work_target.vertex_count()] };
    'schedule: for &weight in &options.closest_point_weights {
        for round in 0..options.iterations_per_step.max(1) {
            let before = x.clone();
            let (extra, extra_rhs) = closest_point_terms(&x[..n], &mut hints, source, &work_target, &target_bvh, &target_normals, &target_vertex_normals, weight, options);
            let rhs: Vec<Vec<f64>> = (0..3).map(|r| base_rhs[r].iter().zip(&extra_rhs[r]).map(|(a, b)| a + b).collect()).collect();
            lap(&mut phases.matches);
            let (iterations, relative_residual) = system.solve(&extra, &rhs, &fixed_values, &mut x, round == 0, context, &mut phases, &mut lap)?;
            let next = area_check(&x[..n], source, &rest_areas);
            let accepted = next.collapsed_share <= options.max_collapsed_share.max(state.collapsed_share);
            steps.push(StepReport { closest_point_weight: weight, collapsed_share: next.collapsed_share, accepted, pcg_iterations: iterations, relative_residual });
            if !accepted {
                x = before;
                break 'schedule;
            }
            state = next;
        }
    }
    lap(&mut phases.matches);

    // Fold relaxation: iron out what the schedule folded (see `fold_relaxation`).
    let (relaxation, untangling, surface_untangling, crease_repair) = if options.fold_relaxation_sweeps > 0 {
        let topology = Topology::new(source);
        let mut fixed = vec![false; n];
        for m in markers {
            fixed[m.source_vertex as usize] = true;
        }
        let area_scale = state.area_scale;
        let meter = FoldMeter::new(&source.triangles, &rest_areas, &work_target, &target_bvh, &target_vertex_normals);
        let folded = |p: &[DVec3], f: usize| meter.fold(p, f, area_scale);
        // Each projection starts from the face the same vertex found last time (the answer is the
        // same closest point, found with most of the tree pruned at once).
        let vertex_hints = std::cell::RefCell::new(vec![u32::MAX; n]);
        let project = |v: usize, p: DVec3| {
            let hit = target_bvh.closest_point_near(p, vertex_hints.borrow()[v]);
            hit.map_or(p, |hit| {
                vertex_hints.borrow_mut()[v] = hit.point.face;
                hit.position
            })
        };
        let relaxation = relax_folds(
            &mut x[..n],
            &source.triangles,
            &topology,
            &fixed,
            &folded,
            &project,
            &FoldRelaxationOptions { sweeps: options.fold_relaxation_sweeps, ..Default::default() },
        );
        lap(&mut phases.fold_relaxation);
        let surface = |v: usize, p: DVec3| {
            let hit = target_bvh.closest_point_near(p, vertex_hints.borrow()[v]);
            hit.map_or((p, DVec3::ZERO), |hit| {
                vertex_hints.borrow_mut()[v] = hit.point.face;
                let corners = work_target.triangles[hit.point.face as usize];
                (hit.position, (0..3).map(|k| hit.point.barycentric[k] * target_vertex_normals[corners[k] as usize]).sum::<DVec3>())
            })
        };
        // Untangling judges each move by the figure the report gives: the target face's own normal.
        let by_face = |p: &[DVec3], f: usize| meter.fold_against_face(p, f, area_scale, &target_normals);
        let untangling = untangle(&mut x[..n], &source.triangles, &topology, &fixed, &by_face, &surface, options.untangle_sweeps);
        lap(&mut phases.untangling);
        // What is still flipped, a region at a time on the target's surface (see `surface_untangle`),
        // judged by the report's own flags (collapsed or turned against the target face).
        let report_flipped = |p: &[DVec3], f: usize| {
            let corners = source.triangles[f].map(|v| p[v as usize]);
            collapsed(triangle_area(corners), rest_areas[f], area_scale) || triangle_turned(corners, &target_bvh, &target_normals)
        };
        let surface_untangling = if options.surface_untangle_rings > 0 {
            let on = surface_untangle::Target {
                surface: surface_untangle::Surface { mesh: &work_target, bvh: &target_bvh, vertex_normals: &target_vertex_normals },
                flipped: &report_flipped,
            };
            untangle_on_surface(
                &mut x[..n],
                &rest,
                &source.triangles,
                &topology,
                &fixed,
                &on,
                &SurfaceUntangleOptions {
                    rings: options.surface_untangle_rings,
                    max_slide_edges: options.surface_untangle_max_slide.unwrap_or(f64::INFINITY),
                    ..Default::default()
                },
            )
        } else {
            SurfaceUntangling::default()
        };
        lap(&mut phases.surface_untangling);
        // Crease repair: what no single vertex's move unfolds, a patch at a time (see `crease_repair`),
        // judged by the report's own flags (collapsed or turned against the target face).
        let flipped = &report_flipped;
        let flip_degree = |p: &[DVec3], f: usize| meter.flip_degree(p, f, area_scale, &target_normals);
        let repair_surface = crease_repair::Surface { target: &work_target, target_bvh: &target_bvh, target_normals: &target_normals, flipped, flip_degree: &flip_degree };
        let crease_options = CreaseRepairOptions { rings: options.crease_repair_rings.clone(), ..Default::default() };
        let crease = repair_creases(&mut x[..n], &rest, &source.triangles, &topology, &fixed, &repair_surface, &crease_options);
        lap(&mut phases.crease_repair);
        (relaxation, untangling, surface_untangling, crease)
    } else {
        (FoldRelaxation::default(), Untangling::default(), SurfaceUntangling::default(), CreaseRepair::default())
    };
    let state = evaluate(&x[..n], source, &rest_areas, target_area, &target_bvh, &target_normals);

    let positions: Vec<DVec3> = x[..n].iter().map(|&p| alignment.rotation * p * unit + centre).collect();
    let edit = edit_base.map(|base| MarkerEdit {
        base,
        rest,
        topology: Topology::new(source),
        region: std::cell::RefCell::new(None),
        marker_vertices: markers.iter().map(|m| m.source_vertex).collect(),
        targets: markers.iter().map(|m| to_work(m.target)).collect(),
        positions: x[..n].to_vec(),
        triangles: source.triangles.clone(),
        frame: WorkFrame { rotation: alignment.rotation, centre, unit },
        snap_limit: MARKER_SNAP_RELATIVE * target.diagonal() / unit,
        target_bvh,
        target_normals,
        match_normal_cosine: options.match_normal_cosine,
    });
    let marker_residual_max = markers.iter().map(|m| positions[m.source_vertex as usize].distance(m.target)).fold(0.0, f64::max) / target.diagonal().max(f64::MIN_POSITIVE);
    let result = Correspondence {
        positions,
        flipped: state.flipped,
        figures: CorrespondenceFigures {
            marker_residual_max,
            distance_mean: state.distance_mean * work_to_d,
            distance_p95: state.distance_p95 * work_to_d,
            flipped_triangles: state.flipped_share,
            area_ratio: state.area_ratio,
        },
        steps,
        alignment,
        relaxation,
        untangling,
        surface_untangling,
        crease_repair,
        phases_ms: {
            lap(&mut phases.evaluation);
            phases
        },
    };
    Ok((result, edit))
}

fn check_markers(source: &Mesh, markers: &[Marker]) -> Result<()> {
    if markers.len() < 3 {
        return Err(Error::input(format!("the correspondence needs at least 3 marker pairs, got {}", markers.len())));
    }
    let mut seen = std::collections::HashMap::new();
    for (k, m) in markers.iter().enumerate() {
        if m.source_vertex as usize >= source.vertex_count() {
            return Err(Error::input(format!("marker {k}: source vertex {} is not on the body ({} vertices)", m.source_vertex, source.vertex_count())));
        }
        if !m.target.is_finite() {
            return Err(Error::input(format!("marker {k}: target position {:?} is not finite", m.target)));
        }
        if let Some(other) = seen.insert(m.source_vertex, k) {
            return Err(Error::input(format!("markers {other} and {k} snap to the same source vertex {}; move one of them", m.source_vertex)));
        }
    }
    Ok(())
}

/// The reduced system with its factorization, kept across steps.
///
/// The closest-point terms add to the diagonal and to the corners of one face, entries the gradient
/// rows already couple, so the pattern of `base + extra` is the pattern of `base`: the split into free
/// and fixed unknowns is made once, and each step only copies the base values and adds the extra
/// ones in place (an entry outside the pattern, which the terms never make, is an internal error).
struct System {
    split: FixedSplit,
    base_free: Vec<f64>,
    base_coupling: Vec<f64>,
    /// Per unknown: its index among the free ones, or among the fixed ones.
    slot: Vec<std::result::Result<usize, usize>>,
    solver: Option<SpdSolver>,
}

impl System {
    fn new(base: &CsrMatrix<f64>, fixed: &[usize]) -> Result<Self> {
        let split = FixedSplit::new(base, fixed)?;
        let mut slot = vec![Ok(usize::MAX); base.nrows()];
        for (k, &i) in split.free.iter().enumerate() {
            slot[i] = Ok(k);
        }
        for (k, &i) in split.fixed.iter().enumerate() {
            slot[i] = Err(k);
        }
        Ok(Self { base_free: split.free_matrix.values().to_vec(), base_coupling: split.coupling.values().to_vec(), split, slot, solver: None })
    }

    /// Solves `(base + extra) x = rhs` with the fixed unknowns; writes the result into `x`. With
    /// `refactor` false the factor of the last solve preconditions the PCG instead of a new one.
    /// Returns the PCG iterations and the largest relative residual of the three coordinates.
    fn solve(
        &mut self,
        extra: &Triplets,
        rhs: &[Vec<f64>],
        fixed_values: &[Vec<f64>; 3],
        x: &mut [DVec3],
        refactor: bool,
        context: &SolveContext,
        phases: &mut Phases,
        lap: &mut dyn FnMut(&mut f64),
    ) -> Result<(usize, f64)> {
        self.split.free_matrix.values_mut().copy_from_slice(&self.base_free);
        self.split.coupling.values_mut().copy_from_slice(&self.base_coupling);
        for (r, c, v) in extra.iter() {
            let Ok(row) = self.slot[r] else { continue };
            let added = match self.slot[c] {
                Ok(col) => add_at(&mut self.split.free_matrix, row, col, v),
                Err(col) => add_at(&mut self.split.coupling, row, col, v),
            };
            if !added {
                return Err(Error::internal(format!("correspondence system: closest-point entry ({r}, {c}) lies outside the gradient pattern")));
            }
        }
        let matrix = self.split.free_matrix.clone();
        // The first round of a weight step factors its matrix anew (the symbolic analysis is kept);
        // a repeat round at the same weight only re-matches, so the factor of the round before
        // preconditions its PCG. Measured natively on shirt to cow: 1, 2, 4 and 9 iterations at
        // weights 1, 10, 100 and 1000, against a factorization that costs about 9 of them.
        match &mut self.solver {
            Some(solver) if !refactor => solver.replace_matrix_keep_preconditioner(matrix)?,
            Some(solver) => solver.refactor(matrix)?,
            None => {
                let options = PcgOptions { tolerance: SOLVE_TOLERANCE, ..Default::default() };
                let factor = |m: &CsrMatrix<f64>| Ok(Preconditioner::Cholesky(SparseCholesky::with_layout(m, FACTOR_LAYOUT)?));
                self.solver = Some(context.adopt(SpdSolver::with_preconditioner(matrix, &factor)?.named("correspondence").with_options(options)));
            }
        }
        lap(&mut phases.factorizations);
        let solver = self.solver.as_ref().ok_or_else(|| Error::internal("correspondence solver missing"))?;
        let reduced: Vec<Vec<f64>> = (0..3).map(|r| self.split.reduced_rhs(&rhs[r], &fixed_values[r])).collect::<Result<_>>()?;
        let warm: Vec<Vec<f64>> = (0..3).map(|r| self.split.free.iter().map(|&i| x[i][r]).collect()).collect();
        let solutions = solver.solve_many(&reduced, Some(&warm))?;
        let full: Vec<Vec<f64>> = (0..3).map(|r| self.split.expand(&solutions[r].x, &fixed_values[r])).collect();
        for (i, p) in x.iter_mut().enumerate() {
            *p = DVec3::new(full[0][i], full[1][i], full[2][i]);
        }
        if let Some(i) = x.iter().position(|p| !p.is_finite()) {
            return Err(Error::NonFinite { what: format!("correspondence, unknown {i}") });
        }
        lap(&mut phases.solves);
        Ok((solutions.iter().map(|s| s.iterations).max().unwrap_or(0), solutions.iter().map(|s| s.relative_residual).fold(0.0, f64::max)))
    }
}

/// Adds `value` to the stored entry `(row, col)` of `matrix`; false when the pattern lacks it.
fn add_at(matrix: &mut CsrMatrix<f64>, row: usize, col: usize, value: f64) -> bool {
    let (offsets, columns, values) = matrix.csr_data_mut();
    let range = offsets[row]..offsets[row + 1];
    match columns[range.clone()].binary_search(&col) {
        Ok(k) => {
            values[range.start + k] += value;
            true
        }
        Err(_) => false,
    }
}

/// Per forward query (source vertex) and reverse query (target vertex), the face it matched last.
struct MatchHints {
    forward: Vec<u32>,
    reverse: Vec<u32>,
}

/// Forward (source vertex to target surface) and reverse (target vertex to deformed source) terms.
#[allow(clippy::too_many_arguments)]
fn closest_point_terms(
    deformed: &[DVec3],
    hints: &mut MatchHints,
    source: &Mesh,
    target: &Mesh,
    target_bvh: &Bvh,
    target_normals: &[DVec3],
    target_vertex_normals: &[DVec3],
    weight: f64,
    options: &CorrespondenceOptions,
) -> (Triplets, [Vec<f64>; 3]) {
    let unknowns = deformed.len() + source.triangle_count();
    let mut t = Triplets::with_capacity(unknowns, unknowns, deformed.len() + 9 * target.vertex_count());
    let mut rhs = [vec![0.0; unknowns], vec![0.0; unknowns], vec![0.0; unknowns]];
    let normals = vertex_normals(deformed, &source.triangles);
    let cos_min = options.match_normal_cosine;
    for (i, (&p, &normal)) in deformed.iter().zip(&normals).enumerate() {
        let hit = target_bvh.closest_point_filtered_near(p, options.max_match_distance, &|f| target_normals[f as usize].dot(normal) > cos_min, hints.forward[i]);
        if let Some(hit) = hit {
            hints.forward[i] = hit.point.face;
            t.push(i, i, weight);
            for r in 0..3 {
                rhs[r][i] += weight * hit.position[r];
            }
        }
    }
    if options.reverse_weight > 0.0 {
        let deformed_mesh = Mesh { positions: deformed.to_vec(), ..source.clone() };
        let source_bvh = Bvh::new(&deformed_mesh);
        let face_normals = deformed_mesh.face_normals();
        let w = weight * options.reverse_weight * deformed.len() as f64 / target.vertex_count().max(1) as f64;
        for (j, (&q, &normal)) in target.positions.iter().zip(target_vertex_normals).enumerate() {
            let Some(hit) = source_bvh.closest_point_filtered_near(q, options.max_match_distance, &|f| face_normals[f as usize].dot(normal) > 0.0, hints.reverse[j]) else {
                continue;
            };
            hints.reverse[j] = hit.point.face;
            let tri = source.triangles[hit.point.face as usize];
            let b = hit.point.barycentric;
            for a in 0..3 {
                for c in 0..3 {
                    t.push(tri[a] as usize, tri[c] as usize, w * b[a] * b[c]);
                }
                for r in 0..3 {
                    rhs[r][tri[a] as usize] += w * b[a] * q[r];
                }
            }
        }
    }
    (t, rhs)
}

/// How folded each triangle of the deformed source is (`foldedness`): the turn of its normal from the
/// target's normal interpolated from the target's vertex normals (continuous across the target's
/// edges, so the measure is a continuous function of the positions) and its area over its fair share.
/// Each query starts from the target face the same triangle found last time.
struct FoldMeter<'a> {
    triangles: &'a [[u32; 3]],
    rest_areas: &'a [f64],
    target: &'a Mesh,
    target_bvh: &'a Bvh,
    target_vertex_normals: &'a [DVec3],
    hints: std::cell::RefCell<Vec<u32>>,
}

impl<'a> FoldMeter<'a> {
    fn new(triangles: &'a [[u32; 3]], rest_areas: &'a [f64], target: &'a Mesh, target_bvh: &'a Bvh, target_vertex_normals: &'a [DVec3]) -> Self {
        Self { triangles, rest_areas, target, target_bvh, target_vertex_normals, hints: std::cell::RefCell::new(vec![u32::MAX; triangles.len()]) }
    }

    /// Triangle `f`'s foldedness at `positions`, areas judged against `area_scale` times the rest.
    fn fold(&self, positions: &[DVec3], f: usize, area_scale: f64) -> f64 {
        self.fold_with(positions, f, area_scale, foldedness, &|hit| self.interpolated_normal(hit))
    }

    /// As `fold`, against the normal of the target face closest to the triangle's centroid (what
    /// SPEC section 5's flipped figure looks at; not continuous across the target's edges).
    fn fold_against_face(&self, positions: &[DVec3], f: usize, area_scale: f64, face_normals: &[DVec3]) -> f64 {
        self.measure_against_face(positions, f, area_scale, face_normals, foldedness)
    }

    /// How nearly triangle `f` counts as flipped in the report (turned from the target face's normal or
    /// collapsed below 1% of its share of the area), as a step a few percent wide around each threshold:
    /// summed over triangles it is the report's count, continuous in the positions.
    fn flip_degree(&self, positions: &[DVec3], f: usize, area_scale: f64, face_normals: &[DVec3]) -> f64 {
        self.measure_against_face(positions, f, area_scale, face_normals, |cosine, share| smoothstep(0.05, -0.05, cosine).max(smoothstep(0.0125, 0.0075, share)))
    }

    fn measure_against_face(&self, positions: &[DVec3], f: usize, area_scale: f64, face_normals: &[DVec3], measure: fn(f64, f64) -> f64) -> f64 {
        // On an edge or a corner the closest point belongs to several faces, and which one the query
        // names depends on the tree's order (so on the target's frame): there the normal is the one
        // interpolated from the vertex normals, the same from every face.
        self.fold_with(positions, f, area_scale, measure, &|hit| {
            if hit.point.barycentric.iter().all(|&w| w > 1e-9) {
                face_normals[hit.point.face as usize]
            } else {
                self.interpolated_normal(hit)
            }
        })
    }

    /// `measure(cosine, area share)` of triangle `f` against `normal_at` the target point closest to its
    /// centroid.
    fn fold_with(&self, positions: &[DVec3], f: usize, area_scale: f64, measure: fn(f64, f64) -> f64, normal_at: &dyn Fn(&ClosestPoint) -> DVec3) -> f64 {
        let [a, b, c] = self.triangles[f].map(|v| positions[v as usize]);
        let cross = (b - a).cross(c - a);
        let hint = self.hints.borrow()[f];
        let cosine = self.target_bvh.closest_point_near((a + b + c) / 3.0, hint).map_or(1.0, |hit| {
            self.hints.borrow_mut()[f] = hit.point.face;
            cross.normalize_or_zero().dot(normal_at(&hit))
        });
        measure(cosine, 0.5 * cross.length() / (self.rest_areas[f] * area_scale).max(f64::MIN_POSITIVE))
    }

    /// The target's vertex normals interpolated at `hit`, of unit length.
    fn interpolated_normal(&self, hit: &ClosestPoint) -> DVec3 {
        let corners = self.target.triangles[hit.point.face as usize];
        (0..3).map(|k| hit.point.barycentric[k] * self.target_vertex_normals[corners[k] as usize]).sum::<DVec3>().normalize_or_zero()
    }
}

/// The triangle areas against their rest areas: what the schedule's guard needs, with no queries.
struct AreaCheck {
    /// Total area over the source's (rest) total area.
    area_scale: f64,
    /// Per triangle: area below 1% of its rest area, scaled by `area_scale`.
    collapsed: Vec<bool>,
    collapsed_share: f64,
}

/// SPEC section 5: a triangle has collapsed when its area is below 1% of its rest area scaled by the
/// total area ratio.
fn collapsed(area: f64, rest_area: f64, area_scale: f64) -> bool {
    area < 0.01 * rest_area * area_scale
}

fn area_check(deformed: &[DVec3], source: &Mesh, rest_areas: &[f64]) -> AreaCheck {
    let areas: Vec<f64> = source.triangles.iter().map(|t| triangle_area(t.map(|v| deformed[v as usize]))).collect();
    let total: f64 = areas.iter().sum();
    let rest_total: f64 = rest_areas.iter().sum();
    let area_scale = if rest_total > 0.0 { total / rest_total } else { 1.0 };
    let collapsed: Vec<bool> = (0..areas.len()).map(|f| collapsed(areas[f], rest_areas[f], area_scale)).collect();
    let collapsed_share = collapsed.iter().filter(|&&f| f).count() as f64 / collapsed.len().max(1) as f64;
    AreaCheck { area_scale, collapsed, collapsed_share }
}

struct Evaluation {
    flipped: Vec<bool>,
    flipped_share: f64,
    distance_mean: f64,
    distance_p95: f64,
    area_ratio: f64,
}

/// SPEC section 5 figures of a deformed body in work coordinates (target size 1).
fn evaluate(deformed: &[DVec3], source: &Mesh, rest_areas: &[f64], target_area: f64, target_bvh: &Bvh, target_normals: &[DVec3]) -> Evaluation {
    let areas = area_check(deformed, source, rest_areas);
    let flipped: Vec<bool> =
        source.triangles.iter().enumerate().map(|(f, t)| areas.collapsed[f] || triangle_turned(t.map(|v| deformed[v as usize]), target_bvh, target_normals)).collect();
    let mut distances: Vec<f64> = deformed.iter().map(|&p| target_bvh.closest_point(p).map_or(0.0, |hit| hit.distance)).collect();
    distances.sort_by(f64::total_cmp);
    let distance_mean = distances.iter().sum::<f64>() / distances.len().max(1) as f64;
    let distance_p95 = distances.get(((distances.len() as f64 * 0.95) as usize).min(distances.len().saturating_sub(1))).copied().unwrap_or(0.0);
    let total = areas.area_scale * rest_areas.iter().sum::<f64>();
    Evaluation {
        flipped_share: flipped.iter().filter(|&&f| f).count() as f64 / flipped.len().max(1) as f64,
        flipped,
        distance_mean,
        distance_p95,
        area_ratio: if target_area > 0.0 { total / target_area } else { 0.0 },
    }
}

/// SPEC section 5: a triangle has turned when its normal is more than 90 degrees from the target's
/// normal at its closest point.
fn triangle_turned([a, b, c]: [DVec3; 3], target_bvh: &Bvh, target_normals: &[DVec3]) -> bool {
    let normal = (b - a).cross(c - a).normalize_or_zero();
    target_bvh.closest_point((a + b + c) / 3.0).is_some_and(|hit| normal.dot(target_normals[hit.point.face as usize]) < 0.0)
}
