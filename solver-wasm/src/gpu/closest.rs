//! Batched closest-point queries on the GPU over the BVH of `bvh.rs`.
//!
//! The kernel (`closest.wgsl`) walks the same flat node array in f32 and returns, per query, the
//! face it found nearest; the host then evaluates that face in f64 exactly as the CPU query does
//! (`closest_point_on_triangle`), so the barycentric coordinates, position and distance of a face
//! are bit-for-bit the CPU's. Boxes are rounded outwards to f32 and pruning keeps a slack, so f32
//! never prunes the face the f64 search picks.
//!
//! "Identical" (`compare`): the GPU and CPU name the same face, or, where two faces lie within
//! `tie_tolerance` of each other's distance to the query (a query nearest a shared edge or vertex,
//! or two sheets closer than f32 resolves), either face is the closest point and the two f64
//! distances agree within that tolerance. The CPU breaks such ties by traversal order, which f32
//! rounding of the box distances can change.

use glam::DVec3;

use super::{GpuContext, GpuError, GpuResult};
use crate::bvh::{closest_point_on_triangle, Bvh, ClosestPoint};
use crate::mesh::SurfacePoint;

const NONE: u32 = u32::MAX;
const LEAF_BIT: u32 = 0x8000_0000;
const WG: usize = 64;
const MAX_DEPTH: usize = 60;

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Params {
    queries: u32,
    max_distance_squared: f32,
    use_normals: u32,
    slack: f32,
}

/// A mesh's BVH uploaded, with the f64 corners kept for the host-side evaluation.
pub struct GpuBvh<'a> {
    context: &'a GpuContext,
    corners: Vec<[DVec3; 3]>,
    has_normals: bool,
    nodes: wgpu::Buffer,
    leaf_corners: wgpu::Buffer,
    normals: wgpu::Buffer,
    pipeline: wgpu::ComputePipeline,
}

/// How a GPU result compares with the CPU's (see the module doc).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Agreement {
    /// Same face (and so the same f64 point), or both none.
    Same,
    /// Different faces at distances within the tie tolerance.
    Tie,
    /// Different answers.
    Differ,
}

/// The tie tolerance for a mesh of bounding-box diagonal `extent`: 1e-6 of it (f32 resolves about
/// 6e-8 of a coordinate; the distance computation loses a few more bits).
pub fn tie_tolerance(extent: f64) -> f64 {
    1e-6 * extent
}

/// Compares a CPU and a GPU answer for one query.
pub fn compare(cpu: Option<&ClosestPoint>, gpu: Option<&ClosestPoint>, tolerance: f64, max_distance: f64) -> Agreement {
    match (cpu, gpu) {
        (None, None) => Agreement::Same,
        (Some(c), Some(g)) if c.point.face == g.point.face => {
            if c == g {
                Agreement::Same
            } else {
                Agreement::Differ
            }
        }
        (Some(c), Some(g)) if (c.distance - g.distance).abs() <= tolerance => Agreement::Tie,
        // one side found a face just inside the search radius, the other just outside
        (Some(h), None) | (None, Some(h)) if (h.distance - max_distance).abs() <= tolerance => Agreement::Tie,
        _ => Agreement::Differ,
    }
}

impl<'a> GpuBvh<'a> {
    /// Uploads `bvh`, built over the triangles `triangles` of `positions` (the mesh `Bvh::new` was
    /// given). `face_normals` (one per triangle) enable the normal filter of `closest_points`.
    ///
    /// # Errors
    /// `GpuError::Input` when the sizes disagree or the tree is deeper than the kernel's stack;
    /// `GpuError::OutOfMemory` / `Lost` from the device.
    pub async fn new(context: &'a GpuContext, bvh: &Bvh, positions: &[DVec3], triangles: &[[u32; 3]], face_normals: Option<&[DVec3]>) -> GpuResult<GpuBvh<'a>> {
        if bvh.order.len() != triangles.len() || face_normals.is_some_and(|n| n.len() != triangles.len()) {
            return Err(GpuError::Input(format!("the BVH has {} triangles, the mesh {} (normals {:?})", bvh.order.len(), triangles.len(), face_normals.map(<[DVec3]>::len))));
        }
        if let Some(bad) = triangles.iter().flatten().find(|&&v| v as usize >= positions.len()) {
            return Err(GpuError::Input(format!("a triangle names vertex {bad} of {}", positions.len())));
        }
        let depth = depth(bvh);
        if depth > MAX_DEPTH {
            return Err(GpuError::Input(format!("the BVH is {depth} levels deep; the GPU traversal takes {MAX_DEPTH}")));
        }
        let corners: Vec<[DVec3; 3]> = triangles.iter().map(|t| t.map(|v| positions[v as usize])).collect();
        let mut node_words: Vec<[f32; 8]> = Vec::with_capacity(bvh.nodes.len().max(1));
        for node in &bvh.nodes {
            let lo = node.min.to_array().map(round_down);
            let hi = node.max.to_array().map(round_up);
            let (a, b) = if node.count > 0 { (node.first, node.count | LEAF_BIT) } else { (node.children[0], node.children[1]) };
            node_words.push([lo[0], lo[1], lo[2], f32::from_bits(a), hi[0], hi[1], hi[2], f32::from_bits(b)]);
        }
        let mut leaf: Vec<[f32; 4]> = Vec::with_capacity(3 * bvh.order.len());
        for &face in &bvh.order {
            let c = corners[face as usize];
            for (k, p) in c.iter().enumerate() {
                let w = if k == 0 { f32::from_bits(face) } else { 0.0 };
                leaf.push([p.x as f32, p.y as f32, p.z as f32, w]);
            }
        }
        let normal_words: Vec<[f32; 4]> = face_normals.unwrap_or(&[]).iter().map(|n| [n.x as f32, n.y as f32, n.z as f32, 0.0]).collect();
        let scope = context.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let nodes = context.storage("bvh nodes", &node_words)?;
        let leaf_corners = context.storage("bvh corners", &leaf)?;
        let normals = context.storage("face normals", &normal_words)?;
        if let Some(e) = scope.pop().await {
            return Err(GpuError::OutOfMemory(format!("uploading a {}-triangle BVH: {e}", triangles.len())));
        }
        let pipeline = context.pipeline(&context.closest, "closest_points");
        context.check("uploading the BVH")?;
        Ok(GpuBvh { context, corners, has_normals: face_normals.is_some(), nodes, leaf_corners, normals, pipeline })
    }

    /// The closest point of the mesh to each query within `max_distance` (infinite for none); with
    /// `normals` (one per query; needs the face normals given to `new`) only faces whose normal has a
    /// positive dot product with the query's count, as the correspondence stage's filter.
    ///
    /// # Errors
    /// `GpuError::Input` for non-finite queries or normals without face normals; device errors.
    pub async fn closest_points(&self, queries: &[DVec3], normals: Option<&[DVec3]>, max_distance: f64) -> GpuResult<Vec<Option<ClosestPoint>>> {
        if queries.is_empty() {
            return Ok(Vec::new());
        }
        if self.corners.is_empty() {
            return Ok(vec![None; queries.len()]);
        }
        if normals.is_some() && !self.has_normals {
            return Err(GpuError::Input("a normal filter needs the face normals at upload".into()));
        }
        if normals.is_some_and(|n| n.len() != queries.len()) {
            return Err(GpuError::Input(format!("{} query normals for {} queries", normals.map_or(0, <[DVec3]>::len), queries.len())));
        }
        if let Some(k) = queries.iter().position(|q| !q.is_finite()) {
            return Err(GpuError::Input(format!("query {k} is not finite: {:?}", queries[k])));
        }
        let ctx = self.context;
        let mut words: Vec<[f32; 4]> = Vec::with_capacity(2 * queries.len());
        for (k, q) in queries.iter().enumerate() {
            words.push([q.x as f32, q.y as f32, q.z as f32, 0.0]);
            let n = normals.map_or(DVec3::ZERO, |n| n[k]);
            words.push([n.x as f32, n.y as f32, n.z as f32, 0.0]);
        }
        let max_squared = if max_distance.is_finite() { (max_distance * max_distance * (1.0 + 1e-5)) as f32 } else { f32::MAX };
        let params =
            ctx.uniform("closest params", &Params { queries: queries.len() as u32, max_distance_squared: max_squared, use_normals: u32::from(normals.is_some()), slack: 1e-5 });
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let query_buffer = ctx.storage("queries", &words)?;
        let hits = ctx.storage_zeroed("hits", 2 * queries.len())?;
        if let Some(e) = scope.pop().await {
            return Err(GpuError::OutOfMemory(format!("{} closest-point queries: {e}", queries.len())));
        }
        let group = ctx.bind(&self.pipeline, &[&params, &self.nodes, &self.leaf_corners, &self.normals, &query_buffer, &hits]);
        let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("closest points") });
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &group, &[]);
            let (x, y) = ctx.grid(queries.len(), WG);
            pass.dispatch_workgroups(x, y, 1);
        }
        ctx.queue.submit([encoder.finish()]);
        let out: Vec<u32> = ctx.read_words(&hits, 0, 2 * queries.len()).await?;
        let max_squared64 = max_distance * max_distance;
        Ok(queries
            .iter()
            .enumerate()
            .map(|(k, &q)| {
                let face = out[2 * k];
                if face == NONE || face as usize >= self.corners.len() {
                    return None;
                }
                let [a, b, c] = self.corners[face as usize];
                let (position, barycentric) = closest_point_on_triangle(q, a, b, c);
                let squared = position.distance_squared(q);
                (squared < max_squared64).then(|| ClosestPoint { point: SurfacePoint { face, barycentric }, position, distance: squared.sqrt() })
            })
            .collect())
    }

    /// `closest_points` for native callers.
    ///
    /// # Errors
    /// As `closest_points`.
    #[cfg(not(target_arch = "wasm32"))]
    pub fn closest_points_blocking(&self, queries: &[DVec3], normals: Option<&[DVec3]>, max_distance: f64) -> GpuResult<Vec<Option<ClosestPoint>>> {
        pollster::block_on(self.closest_points(queries, normals, max_distance))
    }
}

fn depth(bvh: &Bvh) -> usize {
    if bvh.nodes.is_empty() {
        return 0;
    }
    let mut deepest = 0;
    let mut stack = vec![(0u32, 1usize)];
    while let Some((index, d)) = stack.pop() {
        deepest = deepest.max(d);
        let node = &bvh.nodes[index as usize];
        if node.count == 0 {
            stack.push((node.children[0], d + 1));
            stack.push((node.children[1], d + 1));
        }
    }
    deepest
}

/// The largest f32 not above `x`.
fn round_down(x: f64) -> f32 {
    let v = x as f32;
    if f64::from(v) > x {
        v.next_down()
    } else {
        v
    }
}

/// The smallest f32 not below `x`.
fn round_up(x: f64) -> f32 {
    let v = x as f32;
    if f64::from(v) < x {
        v.next_up()
    } else {
        v
    }
}
