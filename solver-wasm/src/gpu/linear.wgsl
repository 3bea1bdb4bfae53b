// Linear-algebra kernels of the GPU PCG (f32). Every kernel runs one invocation per vector entry
// (or per CSR row) over a 2D grid of 256-wide workgroups: the entry index is
// gid.x + gid.y * (num_workgroups.x * 256), so vectors longer than 65,535 workgroups still fit.
//
// The scalars buffer holds the CG recurrence's numbers so that whole iterations run without a
// read-back: see the SLOT_* constants (mirrored in pcg.rs).

const WG: u32 = 256u;

const SLOT_RZ: u32 = 0u;      // r . z of the current iteration
const SLOT_PAP: u32 = 1u;     // p . A p
const SLOT_RZ_NEW: u32 = 2u;  // r . z after the update
const SLOT_RR: u32 = 3u;      // r . r after the update
const SLOT_ALPHA: u32 = 4u;
const SLOT_BETA: u32 = 5u;
const SLOT_COUNT: u32 = 6u;   // iterations whose updated r . r stayed above the target
const SLOT_TARGET: u32 = 7u;  // the inner solve's target for r . r

struct Params {
    n: u32,
    // reduce: which scalar slot receives the sum; axpby: unused
    slot: u32,
    // axpby: y = a x + b y
    a: f32,
    b: f32,
}

@group(0) @binding(0) var<uniform> params: Params;

fn entry(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * WG;
}

// ---- y = A x (CSR, one row per invocation) -------------------------------------------------------
@group(0) @binding(1) var<storage, read> row_offsets: array<u32>;
@group(0) @binding(2) var<storage, read> col_indices: array<u32>;
@group(0) @binding(3) var<storage, read> values: array<f32>;
@group(0) @binding(4) var<storage, read> spmv_x: array<f32>;
@group(0) @binding(5) var<storage, read_write> spmv_y: array<f32>;

@compute @workgroup_size(256)
fn spmv(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let row = entry(gid, groups);
    if (row >= params.n) {
        return;
    }
    var sum = 0.0;
    for (var k = row_offsets[row]; k < row_offsets[row + 1u]; k = k + 1u) {
        sum = sum + values[k] * spmv_x[col_indices[k]];
    }
    spmv_y[row] = sum;
}

// ---- dot products: per-workgroup partial sums, then one workgroup sums the partials ---------------
@group(0) @binding(1) var<storage, read> dot_a: array<f32>;
@group(0) @binding(2) var<storage, read> dot_b: array<f32>;
@group(0) @binding(3) var<storage, read_write> partials: array<f32>;

var<workgroup> shared_sum: array<f32, 256>;

@compute @workgroup_size(256)
fn dot_partial(
    @builtin(global_invocation_id) gid: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    let i = entry(gid, groups);
    var v = 0.0;
    if (i < params.n) {
        v = dot_a[i] * dot_b[i];
    }
    shared_sum[lid] = v;
    workgroupBarrier();
    for (var stride = WG / 2u; stride > 0u; stride = stride / 2u) {
        if (lid < stride) {
            shared_sum[lid] = shared_sum[lid] + shared_sum[lid + stride];
        }
        workgroupBarrier();
    }
    if (lid == 0u) {
        partials[wid.x + wid.y * groups.x] = shared_sum[0];
    }
}

@group(0) @binding(1) var<storage, read> reduce_in: array<f32>;
@group(0) @binding(2) var<storage, read_write> reduce_scalars: array<f32>;

// Sums params.n partials into reduce_scalars[params.slot]; dispatched as one workgroup.
@compute @workgroup_size(256)
fn reduce(@builtin(local_invocation_index) lid: u32) {
    var v = 0.0;
    for (var i = lid; i < params.n; i = i + WG) {
        v = v + reduce_in[i];
    }
    shared_sum[lid] = v;
    workgroupBarrier();
    for (var stride = WG / 2u; stride > 0u; stride = stride / 2u) {
        if (lid < stride) {
            shared_sum[lid] = shared_sum[lid] + shared_sum[lid + stride];
        }
        workgroupBarrier();
    }
    if (lid == 0u) {
        reduce_scalars[params.slot] = shared_sum[0];
    }
}

// ---- the CG scalars (one invocation) --------------------------------------------------------------
@group(0) @binding(1) var<storage, read_write> cg_scalars: array<f32>;

@compute @workgroup_size(1)
fn cg_alpha() {
    _ = params.n; // keeps binding 0 in the layout, as every kernel's bind group has it
    let pap = cg_scalars[SLOT_PAP];
    cg_scalars[SLOT_ALPHA] = select(0.0, cg_scalars[SLOT_RZ] / pap, pap > 0.0);
}

@compute @workgroup_size(1)
fn cg_beta() {
    _ = params.n;
    let rz = cg_scalars[SLOT_RZ];
    cg_scalars[SLOT_BETA] = select(0.0, cg_scalars[SLOT_RZ_NEW] / rz, rz > 0.0);
    // batches run past convergence; this counts the iterations that were needed
    if (cg_scalars[SLOT_RR] > cg_scalars[SLOT_TARGET]) {
        cg_scalars[SLOT_COUNT] = cg_scalars[SLOT_COUNT] + 1.0;
    }
    cg_scalars[SLOT_RZ] = cg_scalars[SLOT_RZ_NEW];
}

// ---- vector updates --------------------------------------------------------------------------------
@group(0) @binding(1) var<storage, read> upd_scalars: array<f32>;
@group(0) @binding(2) var<storage, read> upd_p: array<f32>;
@group(0) @binding(3) var<storage, read> upd_ap: array<f32>;
@group(0) @binding(4) var<storage, read_write> upd_x: array<f32>;
@group(0) @binding(5) var<storage, read_write> upd_r: array<f32>;

// x += alpha p, r -= alpha A p
@compute @workgroup_size(256)
fn update_xr(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = entry(gid, groups);
    if (i >= params.n) {
        return;
    }
    let alpha = upd_scalars[SLOT_ALPHA];
    upd_x[i] = upd_x[i] + alpha * upd_p[i];
    upd_r[i] = upd_r[i] - alpha * upd_ap[i];
}

@group(0) @binding(1) var<storage, read> dir_scalars: array<f32>;
@group(0) @binding(2) var<storage, read> dir_z: array<f32>;
@group(0) @binding(3) var<storage, read_write> dir_p: array<f32>;

// p = z + beta p
@compute @workgroup_size(256)
fn update_p(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = entry(gid, groups);
    if (i >= params.n) {
        return;
    }
    dir_p[i] = dir_z[i] + dir_scalars[SLOT_BETA] * dir_p[i];
}

@group(0) @binding(1) var<storage, read> scale_d: array<f32>;
@group(0) @binding(2) var<storage, read> scale_in: array<f32>;
@group(0) @binding(3) var<storage, read_write> scale_out: array<f32>;

// out = d * in (entrywise; the Jacobi preconditioner with d = 1 / diag A)
@compute @workgroup_size(256)
fn scale(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = entry(gid, groups);
    if (i >= params.n) {
        return;
    }
    scale_out[i] = scale_d[i] * scale_in[i];
}

@group(0) @binding(1) var<storage, read> axpby_x: array<f32>;
@group(0) @binding(2) var<storage, read_write> axpby_y: array<f32>;

// y = a x + b y
@compute @workgroup_size(256)
fn axpby(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = entry(gid, groups);
    if (i >= params.n) {
        return;
    }
    axpby_y[i] = params.a * axpby_x[i] + params.b * axpby_y[i];
}

@group(0) @binding(1) var<storage, read> cheb_d: array<f32>;
@group(0) @binding(2) var<storage, read> cheb_r: array<f32>;
@group(0) @binding(3) var<storage, read> cheb_az: array<f32>;
@group(0) @binding(4) var<storage, read_write> cheb_dir: array<f32>;
@group(0) @binding(5) var<storage, read_write> cheb_z: array<f32>;

// One Chebyshev step on D^-1 A z = D^-1 r: dir = a D^-1 (r - A z) + b dir; z += dir.
@compute @workgroup_size(256)
fn chebyshev_step(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = entry(gid, groups);
    if (i >= params.n) {
        return;
    }
    let dir = params.a * cheb_d[i] * (cheb_r[i] - cheb_az[i]) + params.b * cheb_dir[i];
    cheb_dir[i] = dir;
    cheb_z[i] = cheb_z[i] + dir;
}
