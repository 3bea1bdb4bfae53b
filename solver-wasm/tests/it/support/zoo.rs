//! A procedural quadruped "zoo" (issue 16): characters the pipeline has never seen, with their
//! landmarks known by construction, to test the whole transfer on many shapes and poses.
//!
//! `#[path]`-included by tests/zoo_generator.rs and examples/zoo.rs (a folder, so cargo does not build
//! it as a test); it uses only the crate's public API and glam.
//!
//! A character is a skeleton of bones (torso, neck, head, tail, four legs of three segments each),
//! each carrying tapered capsules in its own frame. A pose is a list of rigid rotations of bones (and
//! the bones below them) about their joints, then a translation that puts the lowest point on the
//! ground. The surface is the zero set of a smooth union (quadratic smooth-min) of the capsules'
//! distances, polygonized by marching tetrahedra (every grid cube split into 6 Kuhn tetrahedra,
//! mirrored in the cells with x < 0 so that a symmetric pose gives a symmetric triangulation; one
//! vertex per grid edge through a hash map of the edge, so the surface is closed and 2-manifold) on a
//! grid fine enough for the thinnest parts (about 25,000 triangles), then decimated by shortest-edge
//! collapses to `TRIANGLE_TARGET` triangles (irregular, as a scanned or modelled character is) and
//! given a Taubin pass, every vertex projected back onto the zero set, no step allowed to fold.
//! (Marching tetrahedra directly at 7,000 triangles would need cells as thick as a giraffe's legs:
//! they would have to be fattened and would fuse.)
//!
//! Frame: +y up, the animal faces -z, its left is -x (as the cow preset `spot.obj`: 'shoulder l' has
//! x < 0). Landmarks carry the marker names of the presets; each is a ray from a point inside a bone
//! (a joint, a station of the spine) in a direction of that bone's frame, cut with the implicit
//! surface by bisection, then snapped to the nearest point of the triangle mesh. The rays follow where
//! `shirt-human-to-cow.job.json` put its targets on the cow (human up -> animal forward, human front
//! -> animal down): 'hand' is the front foot, 'foot' and 'heel' the hind foot, 'chest' the underside
//! just behind the front legs, and so on (see `Skeleton::new`).
#![allow(dead_code)]

use std::collections::HashMap;

use garment_solver::bvh::Bvh;
use garment_solver::mesh::{Mesh, RawMesh};
use garment_solver::topology::Topology;
use garment_solver::weld::weld;
use glam::{DQuat, DVec3};
use serde_json::{json, Value};

// ---------------------------------------------------------------------------------------------
// Breeds

/// The proportions of a character. Lengths in metres (the cases mix scales anyway); angles in degrees.
#[derive(Debug, Clone, PartialEq)]
pub struct Breed {
    /// Spine length from the hip station to the shoulder station.
    pub body_length: f64,
    /// Torso radius at the shoulders and at the hips.
    pub chest_radius: f64,
    pub hip_radius: f64,
    /// How far the belly hangs below the spine, in torso radii (1 = as the torso; below 0.86 it adds
    /// nothing).
    pub belly: f64,
    /// Height of the hind leg roots above the ground; the front legs are `front_legs` times that.
    pub leg_length: f64,
    pub front_legs: f64,
    /// Radius of the legs at the knee (thinner towards the feet).
    pub leg_radius: f64,
    /// Hind thigh radius at the hip, in leg radii.
    pub thigh: f64,
    pub neck_length: f64,
    /// Neck above the horizontal.
    pub neck_angle: f64,
    pub neck_radius: f64,
    pub head_radius: f64,
    /// Head (snout axis) below the horizontal at rest.
    pub head_pitch: f64,
    pub snout_length: f64,
    /// Snout radius at its tip.
    pub snout_radius: f64,
    pub tail_length: f64,
    pub tail_radius: f64,
    /// Tail below the horizontal (negative: raised).
    pub tail_angle: f64,
}

impl Breed {
    /// Long body, very short legs.
    pub fn dachshund() -> Breed {
        Breed {
            body_length: 0.42,
            chest_radius: 0.09,
            hip_radius: 0.08,
            belly: 1.0,
            leg_length: 0.15,
            front_legs: 1.0,
            leg_radius: 0.03,
            thigh: 1.35,
            neck_length: 0.11,
            neck_angle: 35.0,
            neck_radius: 0.055,
            head_radius: 0.06,
            head_pitch: 10.0,
            snout_length: 0.09,
            snout_radius: 0.028,
            tail_length: 0.22,
            tail_radius: 0.02,
            tail_angle: 10.0,
        }
    }

    /// A labrador-like dog.
    pub fn dog() -> Breed {
        Breed {
            body_length: 0.55,
            chest_radius: 0.15,
            hip_radius: 0.12,
            belly: 0.95,
            leg_length: 0.42,
            front_legs: 1.0,
            leg_radius: 0.038,
            thigh: 1.5,
            neck_length: 0.2,
            neck_angle: 45.0,
            neck_radius: 0.075,
            head_radius: 0.085,
            head_pitch: 10.0,
            snout_length: 0.12,
            snout_radius: 0.04,
            tail_length: 0.35,
            tail_radius: 0.025,
            tail_angle: -10.0,
        }
    }

    pub fn cow() -> Breed {
        Breed {
            body_length: 1.5,
            chest_radius: 0.38,
            hip_radius: 0.34,
            belly: 1.15,
            leg_length: 0.75,
            front_legs: 1.0,
            leg_radius: 0.085,
            thigh: 1.5,
            neck_length: 0.35,
            neck_angle: 20.0,
            neck_radius: 0.22,
            head_radius: 0.2,
            head_pitch: 30.0,
            snout_length: 0.3,
            snout_radius: 0.12,
            tail_length: 0.8,
            tail_radius: 0.045,
            tail_angle: 80.0,
        }
    }

    pub fn horse() -> Breed {
        Breed {
            body_length: 1.4,
            chest_radius: 0.33,
            hip_radius: 0.32,
            belly: 1.0,
            leg_length: 0.95,
            front_legs: 1.0,
            leg_radius: 0.075,
            thigh: 1.6,
            neck_length: 0.75,
            neck_angle: 50.0,
            neck_radius: 0.17,
            head_radius: 0.16,
            head_pitch: 55.0,
            snout_length: 0.42,
            snout_radius: 0.09,
            tail_length: 0.7,
            tail_radius: 0.07,
            tail_angle: 60.0,
        }
    }

    /// Very long neck and legs (the front legs longer: the back slopes).
    pub fn giraffe() -> Breed {
        Breed {
            body_length: 1.5,
            chest_radius: 0.38,
            hip_radius: 0.3,
            belly: 0.95,
            leg_length: 1.9,
            front_legs: 1.12,
            leg_radius: 0.085,
            thigh: 1.6,
            neck_length: 1.9,
            neck_angle: 60.0,
            neck_radius: 0.16,
            head_radius: 0.16,
            head_pitch: 40.0,
            snout_length: 0.3,
            snout_radius: 0.08,
            tail_length: 0.9,
            tail_radius: 0.05,
            tail_angle: 80.0,
        }
    }

    pub fn lion() -> Breed {
        Breed {
            body_length: 1.1,
            chest_radius: 0.26,
            hip_radius: 0.2,
            belly: 0.9,
            leg_length: 0.6,
            front_legs: 1.0,
            leg_radius: 0.07,
            thigh: 1.5,
            neck_length: 0.22,
            neck_angle: 30.0,
            neck_radius: 0.17,
            head_radius: 0.17,
            head_pitch: 5.0,
            snout_length: 0.14,
            snout_radius: 0.09,
            tail_length: 0.9,
            tail_radius: 0.035,
            tail_angle: 45.0,
        }
    }

    /// A house cat: small, tail up.
    pub fn cat() -> Breed {
        Breed {
            body_length: 0.3,
            chest_radius: 0.07,
            hip_radius: 0.065,
            belly: 0.95,
            leg_length: 0.2,
            front_legs: 1.0,
            leg_radius: 0.018,
            thigh: 1.6,
            neck_length: 0.06,
            neck_angle: 40.0,
            neck_radius: 0.04,
            head_radius: 0.05,
            head_pitch: 0.0,
            snout_length: 0.03,
            snout_radius: 0.025,
            tail_length: 0.28,
            tail_radius: 0.014,
            tail_angle: -60.0,
        }
    }

    pub fn pig() -> Breed {
        Breed {
            body_length: 0.9,
            chest_radius: 0.26,
            hip_radius: 0.26,
            belly: 1.0,
            leg_length: 0.36,
            front_legs: 1.0,
            leg_radius: 0.065,
            thigh: 1.5,
            neck_length: 0.12,
            neck_angle: 10.0,
            neck_radius: 0.22,
            head_radius: 0.17,
            head_pitch: 15.0,
            snout_length: 0.22,
            snout_radius: 0.09,
            tail_length: 0.15,
            tail_radius: 0.03,
            tail_angle: -20.0,
        }
    }

    /// Thin: deep chest, narrow waist, long thin legs.
    pub fn greyhound() -> Breed {
        Breed {
            body_length: 0.65,
            chest_radius: 0.15,
            hip_radius: 0.09,
            belly: 0.7,
            leg_length: 0.55,
            front_legs: 1.0,
            leg_radius: 0.032,
            thigh: 1.6,
            neck_length: 0.25,
            neck_angle: 40.0,
            neck_radius: 0.055,
            head_radius: 0.07,
            head_pitch: 15.0,
            snout_length: 0.16,
            snout_radius: 0.03,
            tail_length: 0.45,
            tail_radius: 0.02,
            tail_angle: 60.0,
        }
    }
}

/// The named breeds, in a fixed order.
pub fn breeds() -> Vec<(&'static str, Breed)> {
    vec![
        ("dachshund", Breed::dachshund()),
        ("dog", Breed::dog()),
        ("cow", Breed::cow()),
        ("horse", Breed::horse()),
        ("giraffe", Breed::giraffe()),
        ("lion", Breed::lion()),
        ("cat", Breed::cat()),
        ("pig", Breed::pig()),
        ("greyhound", Breed::greyhound()),
    ]
}

/// A pose, applied to the skeleton before the surface is built.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pose {
    /// Standing.
    Rest,
    /// Diagonal pairs of legs swung forward and back.
    Walk,
    /// Hind legs folded, torso tilted up 40 degrees, front legs straight.
    Sit,
    /// All legs bent, torso lowered.
    Crouch,
    /// Neck and head yawed 40 degrees to the animal's left.
    HeadTurned,
    /// Neck and head lowered towards the ground.
    Grazing,
}

impl Pose {
    pub fn all() -> [Pose; 6] {
        [Pose::Rest, Pose::Walk, Pose::Sit, Pose::Crouch, Pose::HeadTurned, Pose::Grazing]
    }

    pub fn name(self) -> &'static str {
        match self {
            Pose::Rest => "rest",
            Pose::Walk => "walk",
            Pose::Sit => "sit",
            Pose::Crouch => "crouch",
            Pose::HeadTurned => "headturned",
            Pose::Grazing => "grazing",
        }
    }

    /// True when the posed skeleton is its own mirror image in x.
    pub fn symmetric(self) -> bool {
        !matches!(self, Pose::Walk | Pose::HeadTurned)
    }
}

// ---------------------------------------------------------------------------------------------
// Skeleton

/// A tapered capsule: the points within `ra + t (rb - ra)` of the segment `a + t (b - a)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Capsule {
    pub a: DVec3,
    pub b: DVec3,
    pub ra: f64,
    pub rb: f64,
}

#[derive(Debug, Clone)]
struct Bone {
    parent: Option<usize>,
    /// The joint, in world coordinates (current pose).
    origin: DVec3,
    /// World rotation of the bone's frame (current pose).
    rotation: DQuat,
    /// The bone's main direction in its own frame (what `aim` turns).
    axis: DVec3,
    /// Capsules in the bone's frame, relative to `origin`.
    capsules: Vec<Capsule>,
}

/// A ray in a bone's frame: from `from` (inside the body) along `dir`.
#[derive(Debug, Clone, Copy)]
struct Probe {
    bone: usize,
    from: DVec3,
    dir: DVec3,
}

const TORSO: usize = 0;
const NECK: usize = 1;
const HEAD: usize = 2;
const TAIL: usize = 3;
/// Legs: front left, front right, hind left, hind right; segments: upper, lower, foot.
fn leg(k: usize, segment: usize) -> usize {
    4 + 3 * k + segment
}
const UPPER: usize = 0;
const LOWER: usize = 1;
const FOOT: usize = 2;
/// The animal's left is -x.
fn side_of(k: usize) -> f64 {
    if k.is_multiple_of(2) {
        -1.0
    } else {
        1.0
    }
}
fn suffix_of(k: usize) -> &'static str {
    if k.is_multiple_of(2) {
        "l"
    } else {
        "r"
    }
}

#[derive(Debug, Clone)]
struct Skeleton {
    bones: Vec<Bone>,
    landmarks: Vec<(String, Probe)>,
    loops: Vec<(String, [Probe; 4])>,
    /// Disc centres (as probes) and radii cut out for the open variant: both eyes, the mouth.
    holes: Vec<(Probe, f64)>,
    /// Smooth-union width.
    blend: f64,
}

fn dir(x: f64, y: f64, z: f64) -> DVec3 {
    DVec3::new(x, y, z).normalize()
}

fn radians(deg: f64) -> f64 {
    deg.to_radians()
}

impl Skeleton {
    /// The rest skeleton of `b` (standing, facing -z), with its probes.
    fn new(b: &Breed) -> Skeleton {
        let (rc, rh) = (b.chest_radius, b.hip_radius);
        let (front_len, hind_len) = (b.leg_length * b.front_legs, b.leg_length);
        let shoulders = DVec3::new(0.0, front_len + 0.35 * rc, -0.5 * b.body_length);
        let hips = DVec3::new(0.0, hind_len + 0.35 * rh, 0.5 * b.body_length);
        let mut bones = Vec::new();
        let capsule = |a: DVec3, b: DVec3, ra: f64, rb: f64| Capsule { a, b, ra, rb };

        // torso: the spine from the hips (the bone's joint) to the shoulders, and a belly
        let spine_axis = (shoulders - hips).normalize();
        let spine_up = (DVec3::Y - spine_axis * spine_axis.y).normalize();
        let mut torso = vec![capsule(DVec3::ZERO, shoulders - hips, rh, rc)];
        let r_mid = 0.5 * (rc + rh);
        if b.belly > 0.86 {
            let drop = (b.belly - 0.85) * r_mid;
            let at = |t: f64| (shoulders - hips) * t - spine_up * drop;
            torso.push(capsule(at(0.3), at(0.7), 0.85 * r_mid, 0.85 * r_mid));
        }
        bones.push(Bone { parent: None, origin: hips, rotation: DQuat::IDENTITY, axis: spine_axis, capsules: torso });

        // neck, from inside the top of the chest, forward and up
        let neck_base = shoulders + DVec3::new(0.0, 0.3 * rc, 0.05 * rc);
        let neck_axis = DVec3::new(0.0, radians(b.neck_angle).sin(), -radians(b.neck_angle).cos());
        let neck_up = DVec3::new(0.0, radians(b.neck_angle).cos(), radians(b.neck_angle).sin());
        let neck_top = neck_axis * b.neck_length;
        bones.push(Bone {
            parent: Some(TORSO),
            origin: neck_base,
            rotation: DQuat::IDENTITY,
            axis: neck_axis,
            capsules: vec![capsule(DVec3::ZERO, neck_top, 1.2 * b.neck_radius, 0.95 * b.neck_radius)],
        });

        // head, built facing -z in its own frame, then pitched down by `head_pitch`
        let hr = b.head_radius;
        let skull = DVec3::new(0.0, 0.2 * hr, -0.4 * hr);
        let snout_base = skull + DVec3::new(0.0, -0.25 * hr, -0.35 * hr);
        let snout_tip = snout_base + DVec3::new(0.0, 0.0, -b.snout_length);
        bones.push(Bone {
            parent: Some(NECK),
            origin: neck_base + neck_top,
            rotation: DQuat::IDENTITY,
            axis: DVec3::NEG_Z,
            capsules: vec![
                capsule(skull + DVec3::new(0.0, 0.0, 0.25 * hr), skull - DVec3::new(0.0, 0.0, 0.1 * hr), hr, hr),
                capsule(snout_base, snout_tip, (0.72 * hr).max(b.snout_radius), b.snout_radius),
            ],
        });

        // tail, from inside the top of the rump, backward and down
        let tail_axis = DVec3::new(0.0, -radians(b.tail_angle).sin(), radians(b.tail_angle).cos());
        let rt = b.tail_radius;
        bones.push(Bone {
            parent: Some(TORSO),
            origin: hips + DVec3::new(0.0, 0.4 * rh, 0.8 * rh),
            rotation: DQuat::IDENTITY,
            axis: tail_axis,
            capsules: vec![
                capsule(DVec3::ZERO, tail_axis * (0.5 * b.tail_length), rt, 0.8 * rt),
                capsule(tail_axis * (0.5 * b.tail_length), tail_axis * b.tail_length, 0.8 * rt, 0.6 * rt),
            ],
        });

        // legs: upper from the root to the knee, lower to the ankle, foot forward to the toe on the ground
        let rl = b.leg_radius;
        let (r_foot, r_toe) = (0.62 * rl, 0.58 * rl);
        let mut leg_points = Vec::new();
        for k in 0..4 {
            let front = k < 2;
            let side = side_of(k);
            let root = if front { shoulders + DVec3::new(side * 0.55 * rc, -0.35 * rc, 0.15 * rc) } else { hips + DVec3::new(side * 0.55 * rh, -0.35 * rh, -0.1 * rh) };
            let height = root.y;
            let ankle_height = (0.1 * height).max(1.6 * r_foot);
            let foot_length = (0.12 * height).max(1.6 * r_foot);
            // angles from the vertical, positive = the lower end goes back (+z)
            let (a1, a2) = if front { (8.0f64, -6.0f64) } else { (-18.0, 24.0) };
            let half = 0.5 * (height - ankle_height);
            let d1 = DVec3::new(0.0, -radians(a1).cos(), radians(a1).sin());
            let d2 = DVec3::new(0.0, -radians(a2).cos(), radians(a2).sin());
            let knee = root + d1 * (half / radians(a1).cos());
            let ankle = knee + d2 * (half / radians(a2).cos());
            let toe = ankle + DVec3::new(0.0, -(ankle_height - r_toe), -foot_length);
            let thigh = if front { 1.25 * rl } else { b.thigh * rl };
            bones.push(Bone { parent: Some(TORSO), origin: root, rotation: DQuat::IDENTITY, axis: d1, capsules: vec![capsule(DVec3::ZERO, knee - root, thigh, 0.85 * rl)] });
            bones.push(Bone {
                parent: Some(bones.len() - 1),
                origin: knee,
                rotation: DQuat::IDENTITY,
                axis: d2,
                capsules: vec![capsule(DVec3::ZERO, ankle - knee, 0.85 * rl, r_foot)],
            });
            bones.push(Bone {
                parent: Some(bones.len() - 1),
                origin: ankle,
                rotation: DQuat::IDENTITY,
                axis: (toe - ankle).normalize(),
                capsules: vec![capsule(DVec3::ZERO, toe - ankle, r_foot, r_toe)],
            });
            leg_points.push((ankle - knee, toe - ankle));
        }

        // probes
        let probe = |bone: usize, from: DVec3, dir: DVec3| Probe { bone, from, dir };
        // spine station s: 0 at the front leg roots, 1 at the hind leg roots; torso-frame points
        let (z_front, z_hind) = (shoulders.z + 0.15 * rc, hips.z - 0.1 * rh);
        let station = |s: f64| {
            let z = z_front + s * (z_hind - z_front);
            let t = (z - shoulders.z) / (hips.z - shoulders.z);
            shoulders + (hips - shoulders) * t - hips
        };
        let radius_at = |s: f64| {
            let t = (station(s).z + hips.z - shoulders.z) / (hips.z - shoulders.z);
            rc + (rh - rc) * t
        };
        let spine = |name: &str, s: f64, d: DVec3| (name.to_string(), probe(TORSO, station(s), d));
        let mut landmarks = vec![
            ("head top".to_string(), probe(HEAD, skull, DVec3::Y)),
            ("nose".to_string(), probe(HEAD, snout_tip, dir(0.0, 0.3, -1.0))),
            ("chin".to_string(), probe(HEAD, snout_base.lerp(snout_tip, 0.3), dir(0.0, -1.0, -0.3))),
            ("nape".to_string(), probe(NECK, neck_axis * (0.85 * b.neck_length), neck_up)),
            spine("chest", 0.26, -spine_up),
            spine("belly", 0.41, -spine_up),
            spine("upper back", 0.05, spine_up),
            spine("lower back", 0.6, spine_up),
            spine("crotch", 1.0, -spine_up),
            ("rump".to_string(), probe(TORSO, DVec3::ZERO, (-spine_axis - spine_up * 0.35).normalize())),
        ];
        for k in [0usize, 1] {
            let (side, sfx) = (side_of(k), suffix_of(k));
            let (front, hind) = (k, k + 2);
            let lateral = dir(side, 0.15, 0.0);
            let (shin_front, toe_front) = leg_points[front];
            let toe_hind = leg_points[hind].1;
            let sideways = |s: f64, f: f64| station(s) + DVec3::X * (side * f * radius_at(s));
            landmarks.extend([
                (format!("shoulder {sfx}"), probe(leg(front, UPPER), DVec3::ZERO, lateral)),
                (format!("armpit {sfx}"), probe(TORSO, sideways(0.13, 0.45), -spine_up)),
                (format!("elbow {sfx}"), probe(leg(front, LOWER), shin_front * 0.25, dir(side * 0.5, 0.0, 0.85))),
                (format!("hand {sfx}"), probe(leg(front, FOOT), toe_front, dir(0.0, -0.2, -1.0))),
                (format!("hip {sfx}"), probe(leg(hind, UPPER), DVec3::ZERO, lateral)),
                (format!("groin {sfx}"), probe(TORSO, sideways(0.49, 0.3), -spine_up)),
                (format!("knee {sfx}"), probe(leg(hind, LOWER), DVec3::ZERO, DVec3::NEG_Z)),
                (format!("foot {sfx}"), probe(leg(hind, FOOT), toe_hind, dir(0.0, -0.2, -1.0))),
                (format!("heel {sfx}"), probe(leg(hind, FOOT), DVec3::ZERO, dir(0.0, -0.4, 1.0))),
                (format!("side {sfx}"), probe(TORSO, station(0.17), (DVec3::X * side - spine_up * 0.35).normalize())),
            ]);
        }
        // loops: bottom, left (-x), top, right (+x), as the presets' chest, waist and hips targets
        let around = |bone: usize, at: DVec3, up: DVec3| [probe(bone, at, -up), probe(bone, at, DVec3::NEG_X), probe(bone, at, up), probe(bone, at, DVec3::X)];
        let loops = vec![
            ("chest".to_string(), around(TORSO, station(0.17), spine_up)),
            ("waist".to_string(), around(TORSO, station(0.45), spine_up)),
            ("hips".to_string(), around(TORSO, station(0.76), spine_up)),
            ("neck".to_string(), around(NECK, neck_axis * (0.6 * b.neck_length), neck_up)),
        ];
        let holes = vec![
            (probe(HEAD, skull, dir(-0.6, 0.35, -0.72)), 0.2 * hr),
            (probe(HEAD, skull, dir(0.6, 0.35, -0.72)), 0.2 * hr),
            (probe(HEAD, snout_tip, dir(0.0, -0.75, -0.66)), 0.4 * b.snout_radius),
        ];
        let mut skeleton = Skeleton { bones, landmarks, loops, holes, blend: 0.6 * rl };
        skeleton.pitch(HEAD, -b.head_pitch);
        skeleton
    }

    /// The bones below `bone`, itself included (parents always come before their children).
    fn subtree(&self, bone: usize) -> Vec<usize> {
        let mut inside = vec![false; self.bones.len()];
        inside[bone] = true;
        for b in bone + 1..self.bones.len() {
            if let Some(p) = self.bones[b].parent {
                inside[b] = inside[p];
            }
        }
        (0..self.bones.len()).filter(|&b| inside[b]).collect()
    }

    /// Rotates `bone` and the bones below it by `angle` degrees about `axis` (world) through `center`.
    fn rotate_about(&mut self, bone: usize, center: DVec3, axis: DVec3, angle: f64) {
        let r = DQuat::from_axis_angle(axis.normalize(), radians(angle));
        for b in self.subtree(bone) {
            let bone = &mut self.bones[b];
            bone.origin = center + r * (bone.origin - center);
            bone.rotation = (r * bone.rotation).normalize();
        }
    }

    /// Rotates `bone` about its own lateral (x) axis through its joint: positive lifts a bone that
    /// points forward, swings forward one that points down.
    fn pitch(&mut self, bone: usize, angle: f64) {
        let (origin, axis) = (self.bones[bone].origin, self.bones[bone].rotation * DVec3::X);
        self.rotate_about(bone, origin, axis, angle);
    }

    /// Rotates `bone` about the world's vertical through its joint (positive: towards the animal's left).
    fn yaw(&mut self, bone: usize, angle: f64) {
        let origin = self.bones[bone].origin;
        self.rotate_about(bone, origin, DVec3::Y, angle);
    }

    /// Pitches `bone` so that its main direction points as close to `target` (world) as a rotation
    /// about its lateral axis allows.
    fn aim(&mut self, bone: usize, target: DVec3) {
        let b = &self.bones[bone];
        let lateral = b.rotation * DVec3::X;
        let flat = |v: DVec3| (v - lateral * v.dot(lateral)).normalize();
        let (from, to) = (flat(b.rotation * b.axis), flat(target));
        let angle = from.cross(to).dot(lateral).atan2(from.dot(to));
        self.pitch(bone, angle.to_degrees());
    }

    /// The capsules in world coordinates.
    fn world_capsules(&self) -> Vec<Capsule> {
        let mut out = Vec::new();
        for b in &self.bones {
            for c in &b.capsules {
                out.push(Capsule { a: b.origin + b.rotation * c.a, b: b.origin + b.rotation * c.b, ra: c.ra, rb: c.rb });
            }
        }
        out
    }

    fn bone_capsules_lowest(&self, bones: &[usize]) -> f64 {
        let mut low = f64::INFINITY;
        for &k in bones {
            let b = &self.bones[k];
            for c in &b.capsules {
                low = low.min((b.origin + b.rotation * c.a).y - c.ra).min((b.origin + b.rotation * c.b).y - c.rb);
            }
        }
        low
    }

    fn feet(&self) -> Vec<usize> {
        (0..4).map(|k| leg(k, FOOT)).collect()
    }

    /// Puts the lowest point of the capsules on the ground (y = 0).
    fn ground(&mut self) {
        let all: Vec<usize> = (0..self.bones.len()).collect();
        let low = self.bone_capsules_lowest(&all);
        for b in &mut self.bones {
            b.origin.y -= low;
        }
    }

    fn world_probe(&self, p: &Probe) -> (DVec3, DVec3) {
        let b = &self.bones[p.bone];
        (b.origin + b.rotation * p.from, (b.rotation * p.dir).normalize())
    }

    fn posed(&self, pose: Pose) -> Skeleton {
        let mut s = self.clone();
        match pose {
            Pose::Rest => {}
            Pose::Walk => {
                // front left and hind right forward, the other pair back
                for (bone, angle) in [
                    (leg(0, UPPER), 22.0),
                    (leg(0, LOWER), 8.0),
                    (leg(1, UPPER), -15.0),
                    (leg(1, LOWER), -40.0),
                    (leg(1, FOOT), -20.0),
                    (leg(2, UPPER), -20.0),
                    (leg(2, LOWER), 5.0),
                    (leg(3, UPPER), 25.0),
                    (leg(3, LOWER), -30.0),
                    (leg(3, FOOT), 10.0),
                    (NECK, -5.0),
                ] {
                    s.pitch(bone, angle);
                }
                s.yaw(TAIL, 12.0);
            }
            Pose::Sit => {
                let hind_roots = 0.5 * (s.bones[leg(2, UPPER)].origin + s.bones[leg(3, UPPER)].origin);
                s.rotate_about(TORSO, hind_roots, DVec3::X, 40.0);
                s.pitch(NECK, -20.0);
                s.pitch(HEAD, -15.0);
                for k in 0..4 {
                    let (upper, lower, foot) = if k < 2 {
                        (dir(0.0, -1.0, 0.05), dir(0.0, -1.0, -0.05), self.bones[leg(k, FOOT)].rotation * self.bones[leg(k, FOOT)].axis)
                    } else {
                        (dir(0.0, -0.35, -1.0), dir(0.0, -0.55, 1.0), dir(0.0, -0.15, -1.0))
                    };
                    s.aim(leg(k, UPPER), upper);
                    s.aim(leg(k, LOWER), lower);
                    s.aim(leg(k, FOOT), foot);
                }
                s.aim(TAIL, dir(0.0, -0.2, 1.0));
            }
            Pose::Crouch => {
                for k in 0..4 {
                    let bend = if k < 2 { [-30.0, 55.0, -25.0] } else { [30.0, -60.0, 30.0] };
                    for (segment, angle) in bend.into_iter().enumerate() {
                        s.pitch(leg(k, segment), angle);
                    }
                }
                s.pitch(NECK, -15.0);
            }
            Pose::HeadTurned => {
                s.yaw(NECK, 25.0);
                s.yaw(HEAD, 15.0);
            }
            Pose::Grazing => {
                // the steepest neck (up to 70 degrees down) that keeps the head above the feet
                let feet = s.feet();
                let mut best = s.clone();
                for step in 0..=14 {
                    let angle = radians(5.0 * step as f64);
                    let mut t = s.clone();
                    t.aim(NECK, DVec3::new(0.0, -angle.sin(), -angle.cos()));
                    t.aim(HEAD, dir(0.0, -0.8, -0.6));
                    let margin = 0.1 * self.bones[HEAD].capsules[0].ra;
                    if t.bone_capsules_lowest(&[HEAD]) < t.bone_capsules_lowest(&feet) + margin {
                        break;
                    }
                    best = t;
                }
                s = best;
            }
        }
        s.ground();
        s
    }
}

// ---------------------------------------------------------------------------------------------
// The implicit surface

/// Distance-like value of a tapered capsule (negative inside).
fn capsule_distance(c: &Capsule, p: DVec3) -> f64 {
    let ab = c.b - c.a;
    let t = ((p - c.a).dot(ab) / ab.length_squared().max(1e-300)).clamp(0.0, 1.0);
    (p - (c.a + ab * t)).length() - (c.ra + (c.rb - c.ra) * t)
}

/// Quadratic smooth minimum of width `k`.
fn smooth_min(a: f64, b: f64, k: f64) -> f64 {
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

/// The smooth union of capsules: negative inside the character.
#[derive(Debug, Clone)]
pub struct Field {
    pub capsules: Vec<Capsule>,
    pub blend: f64,
    /// Evaluate at |x| (the skeleton is its own mirror image): makes the field exactly symmetric.
    pub symmetric: bool,
}

impl Field {
    pub fn value(&self, p: DVec3) -> f64 {
        let p = if self.symmetric { DVec3::new(p.x.abs(), p.y, p.z) } else { p };
        let mut d = f64::INFINITY;
        for c in &self.capsules {
            d = if d.is_finite() { smooth_min(d, capsule_distance(c, p), self.blend) } else { capsule_distance(c, p) };
        }
        d
    }

    pub fn gradient(&self, p: DVec3, step: f64) -> DVec3 {
        let e = |v: DVec3| self.value(p + v * step) - self.value(p - v * step);
        DVec3::new(e(DVec3::X), e(DVec3::Y), e(DVec3::Z)) / (2.0 * step)
    }

    /// Where the ray from `from` (inside) along `dir` first leaves the surface (bisection to the
    /// precision of floating point); `from` itself when it is not inside.
    pub fn ray_exit(&self, from: DVec3, dir: DVec3, step: f64) -> DVec3 {
        if self.value(from) >= 0.0 {
            return from;
        }
        let (mut lo, mut hi) = (0.0, step);
        while self.value(from + dir * hi) < 0.0 {
            lo = hi;
            hi += step;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if self.value(from + dir * mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        from + dir * (0.5 * (lo + hi))
    }

    /// Bounding box of the capsules.
    pub fn bounds(&self) -> (DVec3, DVec3) {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        for c in &self.capsules {
            lo = lo.min(c.a - DVec3::splat(c.ra)).min(c.b - DVec3::splat(c.rb));
            hi = hi.max(c.a + DVec3::splat(c.ra)).max(c.b + DVec3::splat(c.rb));
        }
        (lo, hi)
    }

    /// Rough surface area (capsule sides and end spheres, overlaps counted twice).
    fn area_estimate(&self) -> f64 {
        let pi = std::f64::consts::PI;
        self.capsules.iter().map(|c| pi * (c.ra + c.rb) * (c.b - c.a).length() + 2.0 * pi * (c.ra * c.ra + c.rb * c.rb)).sum()
    }
}

/// Marching tetrahedra over the grid of spacing `h` whose x nodes are the multiples of `h` (so x = 0
/// is a node plane) and which covers `lo..hi` with two cells to spare. Each cube is split into the 6
/// Kuhn tetrahedra of its diagonal (0,0,0)-(1,1,1), mirrored in x for the cubes with x < 0: the
/// tetrahedra meet face to face everywhere and a mirror-symmetric field gives a mirror-symmetric
/// triangulation. Triangles are oriented with the outside (field > 0) in front.
fn marching_tetrahedra(field: &Field, lo: DVec3, hi: DVec3, h: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let half = ((lo.x.abs().max(hi.x.abs())) / h).ceil() as usize + 2;
    let y0 = (lo.y / h).floor() * h - 2.0 * h;
    let z0 = (lo.z / h).floor() * h - 2.0 * h;
    let (nx, ny, nz) = (2 * half + 1, ((hi.y - y0) / h).ceil() as usize + 3, ((hi.z - z0) / h).ceil() as usize + 3);
    let node = |i: usize, j: usize, k: usize| i + nx * (j + ny * k);
    let position = |i: usize, j: usize, k: usize| DVec3::new((i as f64 - half as f64) * h, y0 + j as f64 * h, z0 + k as f64 * h);
    // values kept a twentieth of a cell away from zero (the surface moves that much at most): no
    // crossing falls near a node, so no triangle degenerates
    let nudge = 0.05 * h;
    let mut values = vec![0.0f64; nx * ny * nz];
    for k in 0..nz {
        for j in 0..ny {
            // a symmetric field: the x < 0 nodes copy their mirror images
            let first = if field.symmetric { half } else { 0 };
            for i in first..nx {
                let v = field.value(position(i, j, k));
                values[node(i, j, k)] = if v.abs() >= nudge {
                    v
                } else if v < 0.0 {
                    -nudge
                } else {
                    nudge
                };
            }
            for i in 0..first {
                values[node(i, j, k)] = values[node(2 * half - i, j, k)];
            }
        }
    }
    const PERMUTATIONS: [[usize; 3]; 6] = [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]];
    // (and, in case, crossings stay this share of an edge away from its nodes)
    const KEEP_OFF: f64 = 0.01;
    let mut vertex_of_edge: HashMap<(u32, u32), u32> = HashMap::new();
    let mut positions: Vec<DVec3> = Vec::new();
    let mut triangles: Vec<[u32; 3]> = Vec::new();
    let mut crossing = |a: usize, b: usize, positions: &mut Vec<DVec3>, ps: &[DVec3; 4], fs: &[f64; 4], ids: &[usize; 4]| -> u32 {
        let (na, nb) = (ids[a], ids[b]);
        let (a, b) = if na < nb { (a, b) } else { (b, a) };
        let key = (ids[a] as u32, ids[b] as u32);
        *vertex_of_edge.entry(key).or_insert_with(|| {
            let t = (fs[a] / (fs[a] - fs[b])).clamp(KEEP_OFF, 1.0 - KEEP_OFF);
            positions.push(ps[a] + (ps[b] - ps[a]) * t);
            (positions.len() - 1) as u32
        })
    };
    for k in 0..nz - 1 {
        for j in 0..ny - 1 {
            for i in 0..nx - 1 {
                let mirrored = i < half;
                let corner = |c: [usize; 3]| {
                    let cx = if mirrored { 1 - c[0] } else { c[0] };
                    node(i + cx, j + c[1], k + c[2])
                };
                let mut any_in = false;
                let mut any_out = false;
                for c in 0..8 {
                    let v = values[corner([c & 1, (c >> 1) & 1, (c >> 2) & 1])];
                    any_in |= v < 0.0;
                    any_out |= v >= 0.0;
                }
                if !(any_in && any_out) {
                    continue;
                }
                for perm in PERMUTATIONS {
                    let mut c = [0usize; 3];
                    let mut corners = [[0usize; 3]; 4];
                    for (step, &axis) in perm.iter().enumerate() {
                        c[axis] = 1;
                        corners[step + 1] = c;
                    }
                    let ids = corners.map(corner);
                    let fs = ids.map(|n| values[n]);
                    let ps = ids.map(|n| {
                        let (i, rest) = (n % nx, n / nx);
                        position(i, rest % ny, rest / ny)
                    });
                    let inside: Vec<usize> = (0..4).filter(|&v| fs[v] < 0.0).collect();
                    let outside: Vec<usize> = (0..4).filter(|&v| fs[v] >= 0.0).collect();
                    let mut tris: Vec<[u32; 3]> = Vec::new();
                    match inside.len() {
                        1 | 3 => {
                            let (lone, others) = if inside.len() == 1 { (inside[0], &outside) } else { (outside[0], &inside) };
                            tris.push([0, 1, 2].map(|m| crossing(lone, others[m], &mut positions, &ps, &fs, &ids)));
                        }
                        2 => {
                            let (a, b, c, d) = (inside[0], inside[1], outside[0], outside[1]);
                            let q = [(a, c), (a, d), (b, d), (b, c)].map(|(u, v)| crossing(u, v, &mut positions, &ps, &fs, &ids));
                            let p = q.map(|v| positions[v as usize]);
                            if (p[0] - p[2]).length_squared() <= (p[1] - p[3]).length_squared() {
                                tris.push([q[0], q[1], q[2]]);
                                tris.push([q[0], q[2], q[3]]);
                            } else {
                                tris.push([q[0], q[1], q[3]]);
                                tris.push([q[1], q[2], q[3]]);
                            }
                        }
                        _ => {}
                    }
                    for mut t in tris {
                        let [p0, p1, p2] = t.map(|v| positions[v as usize]);
                        let n = (p1 - p0).cross(p2 - p0);
                        let front: f64 = outside.iter().map(|&o| n.dot(ps[o] - p0)).sum();
                        if front < 0.0 {
                            t.swap(1, 2);
                        }
                        triangles.push(t);
                    }
                }
            }
        }
    }
    (positions, triangles)
}

/// Triangles sharing each edge.
fn faces_by_edge(triangles: &[[u32; 3]]) -> HashMap<(u32, u32), Vec<u32>> {
    let mut by_edge: HashMap<(u32, u32), Vec<u32>> = HashMap::new();
    for (f, t) in triangles.iter().enumerate() {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            by_edge.entry((a.min(b), a.max(b))).or_default().push(f as u32);
        }
    }
    by_edge
}

/// Of the triangles with `keep` set, those of the largest edge-connected piece (on a tie, the first).
fn largest_piece(triangles: &[[u32; 3]], keep: &[bool]) -> Vec<bool> {
    let by_edge = faces_by_edge(triangles);
    let mut piece = vec![u32::MAX; triangles.len()];
    let (mut best, mut best_size) = (u32::MAX, 0usize);
    for start in 0..triangles.len() {
        if !keep[start] || piece[start] != u32::MAX {
            continue;
        }
        let id = start as u32;
        let mut stack = vec![start];
        piece[start] = id;
        let mut size = 0usize;
        while let Some(f) = stack.pop() {
            size += 1;
            let t = triangles[f];
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                for &g in &by_edge[&(a.min(b), a.max(b))] {
                    if keep[g as usize] && piece[g as usize] == u32::MAX {
                        piece[g as usize] = id;
                        stack.push(g as usize);
                    }
                }
            }
        }
        if size > best_size {
            (best, best_size) = (id, size);
        }
    }
    piece.iter().map(|&p| p == best).collect()
}

fn kept(triangles: &[[u32; 3]], keep: &[bool]) -> Vec<[u32; 3]> {
    triangles.iter().zip(keep).filter(|(_, &k)| k).map(|(t, _)| *t).collect()
}

/// Drops the vertices no triangle uses (renumbering in order of first use).
fn compact(positions: &[DVec3], triangles: &[[u32; 3]]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let mut new_index = vec![u32::MAX; positions.len()];
    let mut out_positions = Vec::new();
    let out_triangles = triangles
        .iter()
        .map(|t| {
            t.map(|v| {
                if new_index[v as usize] == u32::MAX {
                    new_index[v as usize] = out_positions.len() as u32;
                    out_positions.push(positions[v as usize]);
                }
                new_index[v as usize]
            })
        })
        .collect();
    (out_positions, out_triangles)
}

/// Sorted, deduplicated vertex neighbours.
fn neighbours(count: usize, triangles: &[[u32; 3]]) -> Vec<Vec<u32>> {
    let mut n = vec![Vec::new(); count];
    for t in triangles {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            n[a as usize].push(b);
            n[b as usize].push(a);
        }
    }
    for list in &mut n {
        list.sort_unstable();
        list.dedup();
    }
    n
}

/// Moves each vertex to `target` where it can: the moves of the vertices of any triangle that would
/// turn by more than 45 degrees or shrink below a fifth of its area, and of any two neighbours that
/// would make a sharper crease than before beyond 105 degrees, are undone (repeatedly, as undoing one
/// can upset a neighbour), so that smoothing never folds the surface. Decisions depend on the
/// geometry alone, not on the vertex order, so a symmetric mesh stays symmetric.
fn guarded_move(positions: &mut [DVec3], triangles: &[[u32; 3]], target: &[DVec3]) {
    let area_vector = |p: &[DVec3], t: &[u32; 3]| (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize]);
    let before: Vec<DVec3> = triangles.iter().map(|t| area_vector(positions, t)).collect();
    let mut neighbours: Vec<[usize; 2]> = faces_by_edge(triangles).into_values().filter(|f| f.len() == 2).map(|f| [f[0] as usize, f[1] as usize]).collect();
    neighbours.sort_unstable();
    let crease_before: Vec<f64> = neighbours.iter().map(|&[f, g]| before[f].normalize_or_zero().dot(before[g].normalize_or_zero())).collect();
    let old = positions.to_vec();
    let mut moving = vec![true; positions.len()];
    loop {
        for v in 0..positions.len() {
            positions[v] = if moving[v] { target[v] } else { old[v] };
        }
        let after: Vec<DVec3> = triangles.iter().map(|t| area_vector(positions, t)).collect();
        let mut stop = vec![false; triangles.len()];
        for (f, (n, a)) in after.iter().zip(&before).enumerate() {
            let (ln, la) = (n.length(), a.length());
            stop[f] = !(n.dot(*a) > 0.7 * ln * la && ln > 0.2 * la);
        }
        for (&[f, g], &was) in neighbours.iter().zip(&crease_before) {
            let now = after[f].normalize_or_zero().dot(after[g].normalize_or_zero());
            if now < -0.25 && now < was {
                stop[f] = true;
                stop[g] = true;
            }
        }
        let mut undone = false;
        for (t, _) in triangles.iter().zip(&stop).filter(|(_, &s)| s) {
            for &v in t {
                undone |= std::mem::replace(&mut moving[v as usize], false);
            }
        }
        if !undone {
            return;
        }
    }
}

/// Taubin smoothing (lambda 0.5, mu -0.53, uniform weights), `passes` times, then each vertex
/// projected onto the zero set of `field`; every step guarded against folds.
fn smooth_and_project(positions: &mut [DVec3], triangles: &[[u32; 3]], field: &Field, passes: usize, h: f64) {
    let ring = neighbours(positions.len(), triangles);
    for _ in 0..passes {
        for factor in [0.5, -0.53] {
            let moved: Vec<DVec3> = (0..positions.len())
                .map(|v| {
                    let n = &ring[v];
                    let mean = n.iter().map(|&u| positions[u as usize]).sum::<DVec3>() / n.len() as f64;
                    positions[v] + (mean - positions[v]) * factor
                })
                .collect();
            guarded_move(positions, triangles, &moved);
        }
    }
    let projected: Vec<DVec3> = positions.iter().map(|&p| field.project(p, h)).collect();
    guarded_move(positions, triangles, &projected);
}

fn triangle_area(p: &[DVec3], t: &[u32; 3]) -> f64 {
    0.5 * (p[t[1] as usize] - p[t[0] as usize]).cross(p[t[2] as usize] - p[t[0] as usize]).length()
}

fn to_mesh(positions: Vec<DVec3>, triangles: &[[u32; 3]], name: &str) -> Mesh {
    let raw = RawMesh { positions, corner_positions: triangles.iter().flatten().copied().collect(), ..RawMesh::default() };
    weld(raw, name).unwrap_or_else(|e| panic!("zoo {name}: {e}"))
}

/// Triangles wanted on a character.
pub const TRIANGLE_TARGET: f64 = 7000.0;

impl Field {
    /// The field as polygonized on a grid of spacing `h`: capsules at least a cell thick (thinner ones
    /// could fall between the nodes) and blends at least 1.5 cells wide (a sharper crease folds the
    /// triangulation).
    fn at_resolution(&self, h: f64) -> Field {
        let mut f = self.clone();
        for c in &mut f.capsules {
            c.ra = c.ra.max(1.05 * h);
            c.rb = c.rb.max(1.05 * h);
        }
        f.blend = f.blend.max(1.5 * h);
        f
    }

    /// `p` moved onto the zero set by two Newton steps (each at most half a cell).
    fn project(&self, p: DVec3, h: f64) -> DVec3 {
        let mut p = p;
        for _ in 0..2 {
            let g = self.gradient(p, 1e-3 * h);
            p -= (g * (self.value(p) / g.length_squared().max(1e-300))).clamp_length_max(0.5 * h);
        }
        p
    }
}

/// 4 sqrt(3) area / (sum of squared edges): 1 for an equilateral triangle, 0 for a degenerate one.
fn quality(a: DVec3, b: DVec3, c: DVec3) -> f64 {
    let squares = (b - a).length_squared() + (c - b).length_squared() + (a - c).length_squared();
    2.0 * 3f64.sqrt() * (b - a).cross(c - a).length() / squares.max(1e-300)
}

/// An edge in the collapse queue, shortest first (ties by vertex numbers: deterministic).
#[derive(Debug, Clone, Copy, PartialEq)]
struct QueuedEdge(f64, u32, u32);

impl Eq for QueuedEdge {}

impl PartialOrd for QueuedEdge {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for QueuedEdge {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        // reversed: BinaryHeap pops the greatest
        other.0.total_cmp(&self.0).then((other.1, other.2).cmp(&(self.1, self.2)))
    }
}

/// Shortest-edge collapse of a closed 2-manifold down to `target` triangles. Each collapse merges the
/// edge's two vertices at its midpoint projected onto `field`, and is skipped when it would break the
/// surface: the link condition (the two vertices share exactly the two neighbours across the edge, so
/// the surface stays a manifold of the same topology), a neighbour left with fewer than 4 edges, a
/// triangle turning by more than 60 degrees or making a crease of more than 105 degrees with a
/// neighbour, or one getting thinner than quality 0.1 (unless it was
/// already). The result is irregular (valences vary), with edges about even in length.
fn decimate(positions: &[DVec3], triangles: &[[u32; 3]], target: usize, field: &Field, h: f64) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    use std::collections::BinaryHeap;
    let mut positions = positions.to_vec();
    let mut triangles = triangles.to_vec();
    let mut alive = vec![true; triangles.len()];
    let mut faces_of: Vec<Vec<u32>> = vec![Vec::new(); positions.len()];
    for (f, t) in triangles.iter().enumerate() {
        for &v in t {
            faces_of[v as usize].push(f as u32);
        }
    }
    let mut heap = BinaryHeap::new();
    let length = |p: &[DVec3], a: u32, b: u32| (p[a as usize] - p[b as usize]).length();
    for t in &triangles {
        for e in 0..3 {
            let (a, b) = (t[e], t[(e + 1) % 3]);
            if a < b {
                heap.push(QueuedEdge(length(&positions, a, b), a, b));
            }
        }
    }
    let ring = |faces_of: &[Vec<u32>], triangles: &[[u32; 3]], v: u32| {
        let mut n: Vec<u32> = faces_of[v as usize].iter().flat_map(|&f| triangles[f as usize]).filter(|&w| w != v).collect();
        n.sort_unstable();
        n.dedup();
        n
    };
    let mut count = triangles.len();
    while count > target {
        let Some(QueuedEdge(len, u, v)) = heap.pop() else { break };
        if faces_of[u as usize].is_empty() || faces_of[v as usize].is_empty() || length(&positions, u, v) != len {
            continue; // a vertex gone, or the edge changed since it was queued
        }
        let shared: Vec<u32> = faces_of[u as usize].iter().copied().filter(|&f| triangles[f as usize].contains(&v)).collect();
        if shared.len() != 2 {
            continue;
        }
        let (ring_u, ring_v) = (ring(&faces_of, &triangles, u), ring(&faces_of, &triangles, v));
        let common: Vec<u32> = ring_u.iter().copied().filter(|w| ring_v.binary_search(w).is_ok()).collect();
        if common.len() != 2 || common.iter().any(|&w| ring(&faces_of, &triangles, w).len() < 4) || ring_u.len() + ring_v.len() - 4 < 3 {
            continue;
        }
        let p = field.project(0.5 * (positions[u as usize] + positions[v as usize]), h);
        let moved = |w: u32| if w == u || w == v { p } else { positions[w as usize] };
        let merged = |w: u32| if w == v { u } else { w };
        let affected: Vec<u32> = faces_of[u as usize].iter().chain(&faces_of[v as usize]).copied().filter(|f| !shared.contains(f)).collect();
        let normal_after = |f: u32| {
            let [a, b, c] = triangles[f as usize].map(moved);
            (b - a).cross(c - a).normalize_or_zero()
        };
        let acceptable = affected.iter().all(|&f| {
            let t = triangles[f as usize];
            let [a, b, c] = t.map(|w| positions[w as usize]);
            let [a2, b2, c2] = t.map(moved);
            let (before, after) = ((b - a).cross(c - a), (b2 - a2).cross(c2 - a2));
            if !(after.dot(before) > 0.5 * after.length() * before.length() && (quality(a2, b2, c2) > 0.1 || quality(a2, b2, c2) >= quality(a, b, c))) {
                return false;
            }
            // nor a sharp crease (over about 105 degrees) with a neighbour across an edge
            let n = normal_after(f);
            let t = t.map(merged);
            (0..3).all(|e| {
                let (x, y) = (t[e], t[(e + 1) % 3]);
                let across = faces_of[x as usize].iter().chain(&faces_of[y as usize]).copied().find(|&g| {
                    g != f && !shared.contains(&g) && {
                        let tg = triangles[g as usize].map(merged);
                        tg.contains(&x) && tg.contains(&y)
                    }
                });
                across.is_none_or(|g| n.dot(normal_after(g)) > -0.25)
            })
        });
        if !acceptable {
            continue;
        }
        positions[u as usize] = p;
        for &f in &shared {
            alive[f as usize] = false;
            for w in triangles[f as usize] {
                faces_of[w as usize].retain(|&g| g != f);
            }
        }
        for f in std::mem::take(&mut faces_of[v as usize]) {
            for w in triangles[f as usize].iter_mut() {
                if *w == v {
                    *w = u;
                }
            }
            faces_of[u as usize].push(f);
        }
        count -= 2;
        for w in ring(&faces_of, &triangles, u) {
            heap.push(QueuedEdge(length(&positions, u, w), u.min(w), u.max(w)));
        }
    }
    compact(&positions, &kept(&triangles, &alive))
}

/// Marching tetrahedra gives about this many triangles per h^2 of surface (measured on the zoo).
const TRIANGLES_PER_CELL_AREA: f64 = 12.0;
/// The fine surface before decimation: enough that the thinnest parts (tail tips, feet) are
/// resolved on most breeds.
const FINE_TRIANGLES: f64 = 60000.0;

/// The closed surface of `field` with `TRIANGLE_TARGET` triangles: marching tetrahedra on a fine grid
/// (a cell of about the thinnest capsule radius / 1.6, or finer than `FINE_TRIANGLES` allow), the
/// largest piece kept, decimated, then a smoothing pass. Returns the vertices, triangles, the grid
/// spacing and the field at that resolution.
fn surface(field: &Field) -> (Vec<DVec3>, Vec<[u32; 3]>, f64, Field) {
    let (lo, hi) = field.bounds();
    let thinnest = field.capsules.iter().map(|c| c.ra.min(c.rb)).fold(f64::INFINITY, f64::min);
    let mut h = (thinnest / 1.6).max((TRIANGLES_PER_CELL_AREA * field.area_estimate() / FINE_TRIANGLES).sqrt());
    let target = TRIANGLE_TARGET as usize;
    loop {
        let f = field.at_resolution(h);
        let (p, t) = marching_tetrahedra(&f, lo - DVec3::splat(h), hi + DVec3::splat(h), h);
        let (p, t) = compact(&p, &kept(&t, &largest_piece(&t, &vec![true; t.len()])));
        if t.len() < 3 * target {
            h /= 1.5;
            continue;
        }
        let (mut p, t) = decimate(&p, &t, target, &f, h);
        smooth_and_project(&mut p, &t, &f, 1, h);
        // no triangle should be degenerate; drop any that is (a hole the tests would see)
        let diagonal = (hi - lo).length();
        let t: Vec<[u32; 3]> = t.into_iter().filter(|tri| triangle_area(&p, tri) > 1e-12 * diagonal * diagonal).collect();
        let (p, t) = compact(&p, &t);
        return (p, t, h, f);
    }
}

/// Removes, around each centre, the edge-connected triangles whose centroid lies within its radius;
/// then also any piece of the rest cut off from the largest one and the triangles round a vertex
/// where two holes would touch, so that each hole leaves one simple boundary loop.
fn cut_holes(positions: &[DVec3], triangles: &[[u32; 3]], holes: &[(DVec3, f64)]) -> (Vec<DVec3>, Vec<[u32; 3]>) {
    let by_edge = faces_by_edge(triangles);
    let centroid = |f: usize| triangles[f].iter().map(|&v| positions[v as usize]).sum::<DVec3>() / 3.0;
    let mut keep = vec![true; triangles.len()];
    for &(center, radius) in holes {
        let start = (0..triangles.len()).min_by(|&a, &b| (centroid(a) - center).length().total_cmp(&(centroid(b) - center).length())).expect("triangles");
        let mut stack = vec![start];
        let mut seen = vec![false; triangles.len()];
        seen[start] = true;
        while let Some(f) = stack.pop() {
            keep[f] = false;
            let t = triangles[f];
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                for &g in &by_edge[&(a.min(b), a.max(b))] {
                    let g = g as usize;
                    if !seen[g] && (centroid(g) - center).length() < radius {
                        seen[g] = true;
                        stack.push(g);
                    }
                }
            }
        }
    }
    loop {
        keep = largest_piece(triangles, &keep);
        // a vertex with more than two boundary edges: two holes touch there
        let mut boundary_edges = vec![0usize; positions.len()];
        for (&(a, b), faces) in &by_edge {
            if faces.iter().filter(|&&f| keep[f as usize]).count() == 1 {
                boundary_edges[a as usize] += 1;
                boundary_edges[b as usize] += 1;
            }
        }
        let mut changed = false;
        for (f, t) in triangles.iter().enumerate() {
            if keep[f] && t.iter().any(|&v| boundary_edges[v as usize] > 2) {
                keep[f] = false;
                changed = true;
            }
        }
        if !changed {
            return compact(positions, &kept(triangles, &keep));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Cases

/// One character of the zoo, ready for a job.
#[derive(Debug, Clone)]
pub struct ZooCase {
    /// `<breed>_<pose>[_open][_<transform>]`: the file stem of its OBJ and job.
    pub name: String,
    pub breed: String,
    pub pose: Pose,
    pub open: bool,
    pub mesh: Mesh,
    /// Named as the presets' markers (28 of shirt-human-to-cow, plus 'side l' and 'side r' of the fox
    /// preset), each on the mesh's surface.
    pub landmarks: Vec<(String, DVec3)>,
    /// chest, waist, hips and neck: 4 points each, bottom, left (-x before any transform), top, right.
    pub loops: Vec<(String, Vec<DVec3>)>,
    /// The farthest a landmark or loop point moved when snapped from the implicit surface to the
    /// mesh, over the mesh's diagonal (how closely the mesh follows the construction).
    pub snap_distance: f64,
    /// Bounding box of the posed skeleton's capsules (thin parts thickened to the grid); under a
    /// similarity, the box of the moved box's corners.
    pub skeleton_box: (DVec3, DVec3),
    /// The similarity applied after construction: p -> scale * rotation * p + translation.
    pub rotation: DQuat,
    pub scale: f64,
    pub translation: DVec3,
}

impl ZooCase {
    pub fn landmark(&self, name: &str) -> Option<DVec3> {
        self.landmarks.iter().find(|(n, _)| n == name).map(|(_, p)| *p)
    }

    pub fn loop_points(&self, name: &str) -> Option<&[DVec3]> {
        self.loops.iter().find(|(n, _)| n == name).map(|(_, p)| p.as_slice())
    }
}

fn snap(bvh: &Bvh, p: DVec3) -> DVec3 {
    bvh.closest_point(p).expect("a mesh with triangles").position
}

/// Builds one character: `breed` in `pose`, closed or with its eyes and mouth open.
pub fn build(breed: &Breed, pose: Pose, open: bool) -> ZooCase {
    let name = breeds().into_iter().find(|(_, b)| b == breed).map(|(n, _)| n).unwrap_or("custom");
    build_named(name, breed, pose, open)
}

fn build_named(breed_name: &str, breed: &Breed, pose: Pose, open: bool) -> ZooCase {
    let mut skeleton = Skeleton::new(breed).posed(pose);
    let field = Field { capsules: skeleton.world_capsules(), blend: skeleton.blend, symmetric: pose.symmetric() };
    let (mut positions, mut triangles, h, mut field) = surface(&field);
    // on the ground: the thickened tips and the blends may reach a little lower than the capsules
    let low = positions.iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    for p in &mut positions {
        p.y -= low;
    }
    for c in &mut field.capsules {
        c.a.y -= low;
        c.b.y -= low;
    }
    for b in &mut skeleton.bones {
        b.origin.y -= low;
    }
    let on_surface = |p: &Probe| {
        let (from, d) = skeleton.world_probe(p);
        field.ray_exit(from, d, 0.25 * h)
    };
    if open {
        let closed = to_mesh(positions.clone(), &triangles, "closed");
        let bvh = Bvh::new(&closed);
        // at least a couple of triangles across, whatever the breed's proportions
        let edges = faces_by_edge(&triangles);
        let edge = edges.keys().map(|&(a, b)| (positions[a as usize] - positions[b as usize]).length()).sum::<f64>() / edges.len() as f64;
        let holes: Vec<(DVec3, f64)> = skeleton.holes.iter().map(|(p, r)| (snap(&bvh, on_surface(p)), r.max(1.5 * edge))).collect();
        (positions, triangles) = cut_holes(&positions, &triangles, &holes);
    }
    let name = format!("{breed_name}_{}{}", pose.name(), if open { "_open" } else { "" });
    let mesh = to_mesh(positions, &triangles, &name);
    let bvh = Bvh::new(&mesh);
    let diagonal = mesh.diagonal();
    let mut snap_distance = 0.0f64;
    let mut place = |p: &Probe| {
        let exact = on_surface(p);
        let snapped = snap(&bvh, exact);
        snap_distance = snap_distance.max((snapped - exact).length() / diagonal);
        snapped
    };
    let landmarks = skeleton.landmarks.iter().map(|(n, p)| (n.clone(), place(p))).collect();
    let loops = skeleton.loops.iter().map(|(n, ps)| (n.clone(), ps.iter().map(&mut place).collect())).collect();
    ZooCase {
        name,
        breed: breed_name.to_string(),
        pose,
        open,
        mesh,
        landmarks,
        loops,
        snap_distance,
        skeleton_box: field.bounds(),
        rotation: DQuat::IDENTITY,
        scale: 1.0,
        translation: DVec3::ZERO,
    }
}

/// `case` moved by the similarity p -> scale * rotation * p + translation (mesh, landmarks, loops and
/// box), named `<name>_<suffix>`. Orientation is kept (scale > 0, a proper rotation).
pub fn transformed(case: &ZooCase, rotation: DQuat, scale: f64, translation: DVec3, suffix: &str) -> ZooCase {
    assert!(scale > 0.0, "a similarity keeps orientation");
    let map = |p: DVec3| rotation * p * scale + translation;
    let mut out = case.clone();
    out.name = format!("{}_{suffix}", case.name);
    out.mesh.name = out.name.clone();
    out.mesh.positions = case.mesh.positions.iter().map(|&p| map(p)).collect();
    out.landmarks = case.landmarks.iter().map(|(n, p)| (n.clone(), map(*p))).collect();
    out.loops = case.loops.iter().map(|(n, ps)| (n.clone(), ps.iter().map(|&p| map(p)).collect())).collect();
    let (lo, hi) = case.skeleton_box;
    let corners: Vec<DVec3> = (0..8).map(|c| map(DVec3::new([lo.x, hi.x][c & 1], [lo.y, hi.y][(c >> 1) & 1], [lo.z, hi.z][(c >> 2) & 1]))).collect();
    out.skeleton_box = corners.iter().fold((DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY)), |(l, h), &p| (l.min(p), h.max(p)));
    out.rotation = (rotation * case.rotation).normalize();
    out.scale = scale * case.scale;
    out.translation = rotation * case.translation * scale + translation;
    out
}

/// The zoo: every breed at rest, the poses spread over the breeds, open variants, and five cases
/// under a similarity (x100 units, turned 90 degrees about y, z up, centimetres turned and moved, an
/// arbitrary tilt at half size).
pub fn cases() -> Vec<ZooCase> {
    use Pose::*;
    let list: [(&str, Pose, bool); 30] = [
        ("dachshund", Rest, false),
        ("dachshund", Walk, false),
        ("dachshund", Sit, true),
        ("dog", Rest, false),
        ("dog", Walk, false),
        ("dog", Sit, false),
        ("dog", Crouch, false),
        ("dog", HeadTurned, true),
        ("dog", Grazing, false),
        ("cow", Rest, false),
        ("cow", Rest, true),
        ("cow", Walk, false),
        ("cow", Grazing, false),
        ("horse", Rest, false),
        ("horse", Walk, false),
        ("horse", Grazing, true),
        ("giraffe", Rest, false),
        ("giraffe", Grazing, false),
        ("giraffe", HeadTurned, false),
        ("lion", Rest, false),
        ("lion", Sit, false),
        ("lion", Crouch, false),
        ("cat", Sit, false),
        ("cat", Crouch, true),
        ("pig", Rest, false),
        ("pig", Walk, true),
        ("greyhound", Rest, false),
        ("greyhound", Walk, false),
        ("greyhound", Crouch, true),
        ("greyhound", HeadTurned, false),
    ];
    let all = breeds();
    let breed = |name: &str| all.iter().find(|(n, _)| *n == name).map(|(_, b)| b.clone()).expect("a named breed");
    let mut out: Vec<ZooCase> = list.iter().map(|&(name, pose, open)| build_named(name, &breed(name), pose, open)).collect();
    let find = |out: &[ZooCase], name: &str| out.iter().find(|c| c.name == name).cloned().expect("a base case");
    let quarter = std::f64::consts::FRAC_PI_2;
    let extra = [
        transformed(&find(&out, "cow_rest"), DQuat::IDENTITY, 100.0, DVec3::ZERO, "x100"),
        transformed(&find(&out, "horse_walk"), DQuat::from_rotation_y(quarter), 1.0, DVec3::ZERO, "turn90"),
        transformed(&find(&out, "dog_sit"), DQuat::from_rotation_x(quarter), 1.0, DVec3::ZERO, "zup"),
        transformed(&find(&out, "pig_rest"), DQuat::from_rotation_y(-quarter), 100.0, DVec3::new(250.0, -40.0, 1000.0), "cm"),
        transformed(&find(&out, "greyhound_headturned"), DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 1.1), 0.5, DVec3::new(0.3, 1.0, -2.0), "tilted"),
    ];
    out.extend(extra);
    out
}

// ---------------------------------------------------------------------------------------------
// Output

/// The mesh as OBJ text (vertices at full precision, 1-based faces).
pub fn obj_text(mesh: &Mesh) -> String {
    let mut text = String::with_capacity(mesh.vertex_count() * 60 + mesh.triangle_count() * 24);
    for p in &mesh.positions {
        text.push_str(&format!("v {} {} {}\n", p.x, p.y, p.z));
    }
    for t in &mesh.triangles {
        text.push_str(&format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1));
    }
    text
}

/// splitmix64: a small seeded generator, the same everywhere.
struct Random(u64);

impl Random {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Uniform in the unit ball.
    fn in_ball(&mut self) -> DVec3 {
        loop {
            let p = DVec3::new(self.unit(), self.unit(), self.unit()) * 2.0 - DVec3::ONE;
            if p.length_squared() <= 1.0 {
                return p;
            }
        }
    }
}

fn array(p: DVec3) -> Value {
    json!([p.x, p.y, p.z])
}

/// The job of `case` from a human job (the preset shirt-human-to-cow): the target body becomes
/// `<case name>.obj` (beside the job file), every marker's target the case's landmark of the same
/// name and every loop's target the case's loop of the same name; the sources, garments and options
/// stay. A marker or loop whose name the case lacks loses its target (the transfer then suggests it).
/// `perturbation = Some((fraction, seed))` moves each marker target by a random offset of up to
/// `fraction` of the diagonal (seeded, deterministic), then snaps it back onto the surface.
pub fn job_json(case: &ZooCase, human_job: &Value, perturbation: Option<(f64, u64)>) -> Value {
    let mut job = human_job.clone();
    job["target_body"] = json!({ "uri": format!("{}.obj", case.name) });
    let bvh = perturbation.map(|_| Bvh::new(&case.mesh));
    let mut random = Random(perturbation.map_or(0, |(_, seed)| seed));
    let reach = perturbation.map_or(0.0, |(fraction, _)| fraction * case.mesh.diagonal());
    if let Some(markers) = job.get_mut("markers").and_then(Value::as_array_mut) {
        for m in markers {
            let found = m.get("name").and_then(Value::as_str).and_then(|n| case.landmark(n));
            let Some(o) = m.as_object_mut() else { continue };
            match found {
                Some(p) => {
                    let p = match &bvh {
                        Some(bvh) => snap(bvh, p + random.in_ball() * reach),
                        None => p,
                    };
                    o.insert("target".into(), array(p));
                }
                None => {
                    o.remove("target");
                }
            }
        }
    }
    if let Some(loops) = job.get_mut("loops").and_then(Value::as_array_mut) {
        for l in loops {
            let found = l.get("name").and_then(Value::as_str).and_then(|n| case.loop_points(n)).map(|ps| ps.iter().map(|&p| array(p)).collect::<Vec<_>>());
            let Some(o) = l.as_object_mut() else { continue };
            match found {
                Some(points) => {
                    o.insert("target".into(), Value::Array(points));
                }
                None => {
                    o.remove("target");
                }
            }
        }
    }
    job
}

/// Mesh figures the tests check: (non-manifold edges, boundary loops, components, Euler characteristic).
pub fn topology_figures(mesh: &Mesh) -> (usize, usize, usize, i64) {
    let t = Topology::new(mesh);
    let euler = mesh.vertex_count() as i64 - t.edges.len() as i64 + mesh.triangle_count() as i64;
    (t.non_manifold_edges.len(), t.boundary_loops.len(), t.component_count, euler)
}
