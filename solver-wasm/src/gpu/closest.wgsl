// Batched closest-point queries (f32), one invocation per query, on the flat BVH of bvh.rs: the same
// traversal (nearest child first, prune by box distance), with a relative slack on the pruning and
// on the "better" test so that f32 rounding never prunes the face the f64 search would pick. The
// host re-evaluates the returned face in f64 (closest.rs).

const WG: u32 = 64u;
const STACK: u32 = 64u;
const NONE: u32 = 0xffffffffu;

struct Params {
    queries: u32,
    // squared search radius (f32 max for none)
    max_distance_squared: f32,
    // 1: accept a face only when face_normal . query_normal > 0
    use_normals: u32,
    // relative slack on squared distances (e.g. 1e-5)
    slack: f32,
}

// min.xyz, left-or-first in w (bitcast); max.xyz, right-or-count in w, count high bit marks a leaf
struct Node {
    lo: vec4<f32>,
    hi: vec4<f32>,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> nodes: array<Node>;
// three corners per triangle, in leaf order; w of the first corner: the face index (bitcast)
@group(0) @binding(2) var<storage, read> corners: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> face_normals: array<vec4<f32>>;
// query point in xyz; normal in the next vec4 (xyz)
@group(0) @binding(4) var<storage, read> queries: array<vec4<f32>>;
// per query: face (NONE when none within range), squared distance (bitcast)
@group(0) @binding(5) var<storage, read_write> hits: array<vec2<u32>>;

fn box_distance_squared(node: Node, p: vec3<f32>) -> f32 {
    let d = max(max(node.lo.xyz - p, p - node.hi.xyz), vec3<f32>(0.0));
    return dot(d, d);
}

// Ericson, Real-Time Collision Detection 5.1.5, as bvh.rs closest_point_on_triangle.
fn closest_on_triangle(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if (d1 <= 0.0 && d2 <= 0.0) {
        return a;
    }
    let bp = p - b;
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if (d3 >= 0.0 && d4 <= d3) {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if (d6 >= 0.0 && d5 <= d6) {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denominator = va + vb + vc;
    if (abs(denominator) < 1e-30) {
        return a;
    }
    return a + ab * (vb / denominator) + ac * (vc / denominator);
}

@compute @workgroup_size(64)
fn closest_points(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let q = gid.x + gid.y * groups.x * WG;
    if (q >= params.queries) {
        return;
    }
    let p = queries[2u * q].xyz;
    let normal = queries[2u * q + 1u].xyz;
    var best_face = NONE;
    var best = params.max_distance_squared;
    var stack: array<u32, 64>;
    var top = 1u;
    stack[0] = 0u;
    while (top > 0u) {
        top = top - 1u;
        let index = stack[top];
        let node = nodes[index];
        // prune with slack: keep a box that f64 might find within the best distance
        if (box_distance_squared(node, p) > best * (1.0 + params.slack)) {
            continue;
        }
        let a_word = bitcast<u32>(node.lo.w);
        let b_word = bitcast<u32>(node.hi.w);
        if ((b_word & 0x80000000u) != 0u) {
            let count = b_word & 0x7fffffffu;
            for (var k = a_word; k < a_word + count; k = k + 1u) {
                let ca = corners[3u * k];
                let face = bitcast<u32>(ca.w);
                if (params.use_normals == 1u && dot(face_normals[face].xyz, normal) <= 0.0) {
                    continue;
                }
                let x = closest_on_triangle(p, ca.xyz, corners[3u * k + 1u].xyz, corners[3u * k + 2u].xyz);
                let d = dot(x - p, x - p);
                if (d < best) {
                    best = d;
                    best_face = face;
                }
            }
        } else if (top + 2u <= STACK) {
            let left = nodes[a_word];
            let right = nodes[b_word];
            let dl = box_distance_squared(left, p);
            let dr = box_distance_squared(right, p);
            if (dl < dr) {
                stack[top] = b_word;
                stack[top + 1u] = a_word;
            } else {
                stack[top] = a_word;
                stack[top + 1u] = b_word;
            }
            top = top + 2u;
        }
    }
    hits[q] = vec2<u32>(best_face, bitcast<u32>(best));
}
