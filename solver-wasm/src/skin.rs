//! A skinned body's rig as the glTF file holds it, and linear-blend skinning of any mesh bound to it.
//!
//! `read_body_rig` reads, beside the welded body `gltf_import` made: the skeleton (the skin's joints
//! and every ancestor node, parents first, with their rest TRS), the inverse bind matrices, the
//! per-vertex JOINTS_0 / WEIGHTS_0 mapped onto the welded vertices, and the animation clips
//! (translation, rotation and scale channels; LINEAR, STEP and CUBICSPLINE samplers). Channels on nodes
//! outside the skeleton and morph-target channels do not move the skin and are dropped with a warning.
//!
//! Mapping onto welded vertices: the importer appends every triangle primitive's vertices in the
//! order it walks the scene (a stack, last child first) and keeps `file_vertex_to_vertex`; this file
//! walks the same way to find each primitive's first file vertex, and checks that every mapped file
//! vertex lies where its welded vertex is (an importer that changed its order fails loudly, never
//! silently maps weights onto other vertices). Several file vertices welded into one place (a UV
//! seam) have their weights averaged, then cut to the 4 largest and normalised.
//!
//! Spaces: the importer applies the mesh node's world transform `M`; glTF ignores that transform for a
//! skinned mesh, which sits where `joint world * inverse bind * v` puts it. `bind_from_import = M^-1`
//! maps the solver's positions back to the file's vertex space, so a garment fitted on the solver's
//! body gets the same inverse bind matrices as the body (exported as they came).
//!
//! Skinning (`skin_positions`): `p' = sum_k w_k S_{j_k} p` with `S_j = world(joint j) * IBM_j * M^-1`,
//! the rest pose being the nodes' own TRS (no clip).

use glam::{DMat4, DQuat, DVec3, DVec4};

use crate::error::{Error, Result};
use crate::mesh::Mesh;

/// A node's local transform: `T * R * S`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    pub translation: DVec3,
    pub rotation: DQuat,
    pub scale: DVec3,
}

impl Transform {
    /// The 4 x 4 matrix `T * R * S`.
    pub fn matrix(&self) -> DMat4 {
        DMat4::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }
}

/// A skeleton node: a joint or an ancestor of one.
#[derive(Debug, Clone)]
pub struct RigNode {
    pub name: String,
    /// Index into `Rig::nodes` of the parent (always before this node), `None` for a root.
    pub parent: Option<usize>,
    pub rest: Transform,
}

/// How a sampler interpolates between keyframes (glTF `interpolation`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolation {
    Linear,
    Step,
    /// Hermite spline; each key has an in-tangent, a value and an out-tangent.
    CubicSpline,
}

impl Interpolation {
    /// The glTF name.
    pub fn gltf_name(self) -> &'static str {
        match self {
            Interpolation::Linear => "LINEAR",
            Interpolation::Step => "STEP",
            Interpolation::CubicSpline => "CUBICSPLINE",
        }
    }
}

/// The node property a channel animates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Property {
    Translation,
    /// Unit quaternions `x, y, z, w`.
    Rotation,
    Scale,
}

impl Property {
    /// The glTF `target.path`.
    pub fn gltf_name(self) -> &'static str {
        match self {
            Property::Translation => "translation",
            Property::Rotation => "rotation",
            Property::Scale => "scale",
        }
    }

    /// Components per value: 3, or 4 for rotations.
    pub fn width(self) -> usize {
        if self == Property::Rotation {
            4
        } else {
            3
        }
    }
}

/// One animated property of one node.
#[derive(Debug, Clone)]
pub struct Channel {
    /// Index into `Rig::nodes`.
    pub node: usize,
    pub property: Property,
    pub interpolation: Interpolation,
    /// #K key times in seconds, strictly increasing.
    pub times: Vec<f32>,
    /// #K values (#3K for CUBICSPLINE: in-tangent, value, out-tangent per key); VEC3 values have `w = 0`.
    pub values: Vec<[f32; 4]>,
}

/// A named animation (glTF `animation`).
#[derive(Debug, Clone)]
pub struct Clip {
    pub name: String,
    /// The last key time of any channel, seconds.
    pub duration: f64,
    pub channels: Vec<Channel>,
}

/// A skeleton with its inverse bind matrices and clips.
#[derive(Debug, Clone)]
pub struct Rig {
    /// Joints and their ancestors, parents first.
    pub nodes: Vec<RigNode>,
    /// #J the `nodes` index of each skin joint, in the skin's order (JOINTS_0 indexes this list).
    pub joints: Vec<usize>,
    /// #J inverse bind matrices (identity where the file gives none).
    pub inverse_bind: Vec<DMat4>,
    /// Maps the solver's (imported) positions to the skinned mesh's own vertex space.
    pub bind_from_import: DMat4,
    pub skin_name: Option<String>,
    pub clips: Vec<Clip>,
}

/// Up to 4 influences per vertex: joint indices into `Rig::joints` and weights summing to 1 (unused
/// slots: joint 0, weight 0).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VertexSkin {
    pub joints: Vec<[u16; 4]>,
    pub weights: Vec<[f32; 4]>,
}

impl VertexSkin {
    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.joints.len()
    }

    /// True without vertices.
    pub fn is_empty(&self) -> bool {
        self.joints.is_empty()
    }

    /// The 4 largest of `influences` (joint, weight), negatives and NaN dropped, normalised to sum 1;
    /// `None` when nothing positive is left.
    pub fn strongest_four(influences: &mut Vec<(u16, f64)>) -> Option<([u16; 4], [f32; 4])> {
        influences.retain(|(_, w)| *w > 0.0 && w.is_finite());
        influences.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        influences.truncate(4);
        let total: f64 = influences.iter().map(|(_, w)| w).sum();
        if influences.is_empty() || total <= 0.0 {
            return None;
        }
        let (mut joints, mut weights) = ([0u16; 4], [0f32; 4]);
        for (k, (j, w)) in influences.iter().enumerate() {
            joints[k] = *j;
            weights[k] = (w / total) as f32;
        }
        // f32 rounding: give the remainder to the largest weight so the sum is 1 to f32 precision.
        let sum: f32 = weights.iter().sum();
        weights[0] += 1.0 - sum;
        Some((joints, weights))
    }
}

/// A body's rig and its per-welded-vertex weights.
#[derive(Debug, Clone)]
pub struct BodyRig {
    pub rig: Rig,
    /// #V weights of the welded body vertices.
    pub skin: VertexSkin,
    /// What was read but not used (morph targets, channels off the skeleton, extra influence sets).
    pub warnings: Vec<String>,
}

/// Reads the rig of the glTF `bytes` whose welded mesh is `mesh` (from `import::read_mesh` of the
/// same bytes). `Ok(None)` when the file has no skinned mesh (an OBJ-like static body).
///
/// # Errors
/// `Error::Input` naming the file when the body is only partly skinned or uses several skins, a
/// joint index or weight is out of range, or an animation's keys are not increasing or do not match
/// its values; `Error::Internal` when the file's vertex order does not match `mesh`.
pub fn read_body_rig(bytes: &[u8], name: &str, resolve: &dyn Fn(&str) -> Option<Vec<u8>>, mesh: &Mesh) -> Result<Option<BodyRig>> {
    if !bytes.starts_with(b"glTF") && bytes.iter().find(|b| !b.is_ascii_whitespace()) != Some(&b'{') {
        return Ok(None); // not glTF (an OBJ): no skin
    }
    let (gltf, buffers) = crate::gltf_import::document_and_buffers(bytes, name, resolve)?;
    let document = &gltf.document;
    if document.skins().next().is_none() {
        return Ok(None);
    }
    let data = |buffer: gltf::Buffer| buffers.get(buffer.index()).map(Vec::as_slice);
    let mut warnings = Vec::new();

    // Walk as gltf_import::read_gltf does, to find each primitive's first file vertex.
    let mut skin_index: Option<usize> = None;
    let mut bind_from_import: Option<DMat4> = None;
    let mut sums: Vec<Vec<(u16, f64)>> = vec![Vec::new(); mesh.vertex_count()];
    let mut seen = vec![false; mesh.vertex_count()];
    let mut file_vertex = 0usize;
    let tolerance = 1e-5 * mesh.diagonal().max(f64::MIN_POSITIVE);
    for (node, world) in import_order(document) {
        let Some(node_mesh) = node.mesh() else { continue };
        for primitive in node_mesh.primitives() {
            if !matches!(primitive.mode(), gltf::mesh::Mode::Triangles | gltf::mesh::Mode::TriangleStrip | gltf::mesh::Mode::TriangleFan) {
                continue;
            }
            let reader = primitive.reader(data);
            let positions: Vec<[f32; 3]> = reader.read_positions().map(|p| p.collect()).unwrap_or_default();
            let node_label = node.name().map(|n| format!("'{n}'")).unwrap_or_else(|| format!("{}", node.index()));
            let Some(skin) = node.skin() else {
                return Err(Error::input(format!("{name}: mesh node {node_label} has no skin while others do; rigging needs every mesh of the body bound to one skin")));
            };
            if *skin_index.get_or_insert(skin.index()) != skin.index() {
                return Err(Error::input(format!("{name}: the body's meshes use several skins ({} and {}); rigging needs one", skin_index.unwrap_or(0), skin.index())));
            }
            let inverse = world.inverse();
            match bind_from_import {
                None => bind_from_import = Some(inverse),
                Some(m) if !m.abs_diff_eq(inverse, 1e-9 * (1.0 + m.to_cols_array().iter().fold(0.0f64, |a, v| a.max(v.abs())))) => {
                    return Err(Error::input(format!("{name}: the skinned mesh nodes have different transforms; rigging needs them equal")));
                }
                Some(_) => {}
            }
            if primitive.get(&gltf::Semantic::Joints(1)).is_some() {
                warnings.push(format!("{name}: JOINTS_1/WEIGHTS_1 (more than 4 influences) are ignored; the 4 of set 0 are renormalised"));
            }
            check_skin_accessors(&primitive, name, &node_label)?;
            let joints: Vec<[u16; 4]> = reader
                .read_joints(0)
                .map(|j| j.into_u16().collect())
                .ok_or_else(|| Error::input(format!("{name}: mesh node {node_label} is skinned but a primitive has no JOINTS_0")))?;
            let weights: Vec<[f32; 4]> = reader
                .read_weights(0)
                .map(|w| w.into_f32().collect())
                .ok_or_else(|| Error::input(format!("{name}: mesh node {node_label} is skinned but a primitive has no WEIGHTS_0")))?;
            if joints.len() != positions.len() || weights.len() != positions.len() {
                return Err(Error::input(format!(
                    "{name}: a primitive of mesh node {node_label} has {} positions, {} JOINTS_0 and {} WEIGHTS_0 entries",
                    positions.len(),
                    joints.len(),
                    weights.len()
                )));
            }
            let joint_count = skin.joints().count();
            for (i, (p, (j, w))) in positions.iter().zip(joints.iter().zip(&weights)).enumerate() {
                let index = file_vertex + i;
                let Some(&v) = mesh.file_vertex_to_vertex.get(index) else {
                    return Err(Error::internal(format!("{name}: file vertex {index} is past the importer's {}", mesh.file_vertex_to_vertex.len())));
                };
                if v == u32::MAX {
                    continue; // no face uses it
                }
                let here = world.transform_point3(DVec3::new(p[0].into(), p[1].into(), p[2].into()));
                if here.distance(mesh.positions[v as usize]) > tolerance {
                    return Err(Error::internal(format!("{name}: file vertex {index} does not lie on welded vertex {v}: the importer's vertex order changed")));
                }
                for k in 0..4 {
                    if !w[k].is_finite() || w[k] < 0.0 {
                        return Err(Error::input(format!("{name}: vertex {i} of mesh node {node_label} has weight {} (weights must be finite and >= 0)", w[k])));
                    }
                    if w[k] > 0.0 {
                        if j[k] as usize >= joint_count {
                            return Err(Error::input(format!("{name}: vertex {i} of mesh node {node_label} names joint {} but the skin has {joint_count}", j[k])));
                        }
                        add(&mut sums[v as usize], j[k], w[k] as f64);
                    }
                }
                seen[v as usize] = true;
            }
            file_vertex += positions.len();
        }
    }
    let Some(skin_index) = skin_index else {
        return Ok(None); // skins, but no mesh node uses one
    };
    if file_vertex != mesh.file_vertex_to_vertex.len() {
        return Err(Error::internal(format!("{name}: {file_vertex} skinned file vertices for the importer's {}", mesh.file_vertex_to_vertex.len())));
    }
    let mut skin_data = VertexSkin::default();
    for (v, mut influences) in sums.into_iter().enumerate() {
        let Some((joints, weights)) = VertexSkin::strongest_four(&mut influences).filter(|_| seen[v]) else {
            return Err(Error::input(format!("{name}: body vertex {v} has no joint with a positive weight")));
        };
        skin_data.joints.push(joints);
        skin_data.weights.push(weights);
    }
    let skin = document.skins().nth(skin_index).ok_or_else(|| Error::internal("skin index"))?;
    let rig = read_rig(document, &skin, &buffers, name, bind_from_import.unwrap_or(DMat4::IDENTITY), &mut warnings)?;
    Ok(Some(BodyRig { rig, skin: skin_data, warnings }))
}

/// JOINTS_0 and WEIGHTS_0 of a primitive are of a type glTF allows (JOINTS_0: VEC4 unsigned byte or
/// short; WEIGHTS_0: VEC4 float, or normalised unsigned byte or short) and their buffer views' strides
/// hold an element: the `gltf` crate's reader hits `unreachable!()` on other component types and
/// slices past an element on a short stride.
///
/// # Errors
/// `Error::Input` naming the file, the mesh node, the attribute and its accessor.
fn check_skin_accessors(primitive: &gltf::Primitive, name: &str, node_label: &str) -> Result<()> {
    use gltf::accessor::{DataType, Dimensions};
    for (semantic, label) in [(gltf::Semantic::Joints(0), "JOINTS_0"), (gltf::Semantic::Weights(0), "WEIGHTS_0")] {
        let Some(accessor) = primitive.get(&semantic) else { continue };
        let (kind, dimensions, normalized) = (accessor.data_type(), accessor.dimensions(), accessor.normalized());
        let allowed = if label == "JOINTS_0" {
            matches!(kind, DataType::U8 | DataType::U16) && !normalized
        } else {
            kind == DataType::F32 && !normalized || matches!(kind, DataType::U8 | DataType::U16) && normalized
        };
        let what = |why: String| Error::input(format!("{name}: mesh node {node_label}: {label} (accessor {}) {why}", accessor.index()));
        if !allowed || dimensions != Dimensions::Vec4 {
            let allows = if label == "JOINTS_0" { "VEC4 of unsigned byte or unsigned short" } else { "VEC4 of float, or of normalised unsigned byte or unsigned short" };
            return Err(what(format!("is {dimensions:?} {kind:?}{}; glTF allows {allows}", if normalized { " normalised" } else { "" })));
        }
        for view in [accessor.view()].into_iter().chain(accessor.sparse().map(|s| Some(s.values().view()))).flatten() {
            if view.stride().is_some_and(|stride| stride < accessor.size()) {
                return Err(what(format!("has elements of {} bytes but buffer view {} has a stride of {}", accessor.size(), view.index(), view.stride().unwrap_or(0))));
            }
        }
    }
    Ok(())
}

fn add(influences: &mut Vec<(u16, f64)>, joint: u16, weight: f64) {
    match influences.iter_mut().find(|(j, _)| *j == joint) {
        Some((_, w)) => *w += weight,
        None => influences.push((joint, weight)),
    }
}

/// Mesh-bearing traversal order of `gltf_import::read_gltf`: the default scene (or every scene, or
/// every root node without scenes), depth first from a stack, with world matrices.
fn import_order(document: &gltf::Document) -> Vec<(gltf::Node<'_>, DMat4)> {
    let mut stack: Vec<(gltf::Node, DMat4)> = Vec::new();
    let scenes: Vec<gltf::Scene> = match document.default_scene() {
        Some(scene) => vec![scene],
        None => document.scenes().collect(),
    };
    if scenes.is_empty() {
        let children: std::collections::HashSet<usize> = document.nodes().flat_map(|n| n.children().map(|c| c.index())).collect();
        stack.extend(document.nodes().filter(|n| !children.contains(&n.index())).map(|n| (n, DMat4::IDENTITY)));
    } else {
        for scene in &scenes {
            stack.extend(scene.nodes().map(|n| (n, DMat4::IDENTITY)));
        }
    }
    let mut out = Vec::new();
    while let Some((node, parent)) = stack.pop() {
        if out.len() > 1_000_000 {
            break; // a cycle; the importer has refused the file already
        }
        let world = parent * DMat4::from_cols_array_2d(&node.transform().matrix().map(|c| c.map(f64::from)));
        stack.extend(node.children().map(|child| (child, world)));
        out.push((node, world));
    }
    out
}

fn read_rig(document: &gltf::Document, skin: &gltf::Skin, buffers: &[Vec<u8>], name: &str, bind_from_import: DMat4, warnings: &mut Vec<String>) -> Result<Rig> {
    let node_count = document.nodes().count();
    let mut parent_of: Vec<Option<usize>> = vec![None; node_count];
    for node in document.nodes() {
        for child in node.children() {
            parent_of[child.index()] = Some(node.index());
        }
    }
    // Joints and ancestors, then parents first (by depth, file order within a depth).
    let mut keep = vec![false; node_count];
    for joint in skin.joints() {
        let mut at = Some(joint.index());
        let mut steps = 0;
        while let Some(n) = at {
            if keep[n] || steps > node_count {
                break;
            }
            keep[n] = true;
            at = parent_of[n];
            steps += 1;
        }
    }
    let depth = |mut n: usize| {
        let mut d = 0;
        while let Some(p) = parent_of[n] {
            n = p;
            d += 1;
            if d > node_count {
                break;
            }
        }
        d
    };
    let mut order: Vec<usize> = (0..node_count).filter(|&n| keep[n]).collect();
    order.sort_by_key(|&n| (depth(n), n));
    let mut rig_index = vec![usize::MAX; node_count];
    for (k, &n) in order.iter().enumerate() {
        rig_index[n] = k;
    }
    let nodes: Vec<RigNode> = order
        .iter()
        .map(|&n| {
            let node = document.nodes().nth(n).ok_or_else(|| Error::internal("node index"))?;
            let (t, r, s) = node.transform().decomposed();
            Ok(RigNode {
                name: node.name().map(str::to_owned).unwrap_or_else(|| format!("node_{n}")),
                parent: parent_of[n].map(|p| rig_index[p]),
                rest: Transform {
                    translation: DVec3::new(t[0].into(), t[1].into(), t[2].into()),
                    rotation: DQuat::from_xyzw(r[0].into(), r[1].into(), r[2].into(), r[3].into()).normalize(),
                    scale: DVec3::new(s[0].into(), s[1].into(), s[2].into()),
                },
            })
        })
        .collect::<Result<_>>()?;
    let joints: Vec<usize> = skin.joints().map(|j| rig_index[j.index()]).collect();
    let data = |buffer: gltf::Buffer| buffers.get(buffer.index()).map(Vec::as_slice);
    let inverse_bind: Vec<DMat4> = match skin.reader(data).read_inverse_bind_matrices() {
        Some(matrices) => matrices.map(|m| DMat4::from_cols_array_2d(&m.map(|c| c.map(f64::from)))).collect(),
        None => vec![DMat4::IDENTITY; joints.len()],
    };
    if inverse_bind.len() != joints.len() {
        return Err(Error::input(format!("{name}: the skin has {} joints but {} inverse bind matrices", joints.len(), inverse_bind.len())));
    }
    if let Some(bad) = inverse_bind.iter().position(|m| !m.is_finite()) {
        return Err(Error::input(format!("{name}: inverse bind matrix {bad} is not finite")));
    }

    let mut clips = Vec::new();
    for animation in document.animations() {
        let clip_name = animation.name().map(str::to_owned).unwrap_or_else(|| format!("animation {}", animation.index()));
        let mut channels = Vec::new();
        let mut dropped = 0;
        for channel in animation.channels() {
            let target = channel.target();
            let property = match target.property() {
                gltf::animation::Property::Translation => Property::Translation,
                gltf::animation::Property::Rotation => Property::Rotation,
                gltf::animation::Property::Scale => Property::Scale,
                gltf::animation::Property::MorphTargetWeights => {
                    dropped += 1;
                    continue;
                }
            };
            let node = rig_index[target.node().index()];
            if node == usize::MAX {
                dropped += 1;
                continue;
            }
            let interpolation = match channel.sampler().interpolation() {
                gltf::animation::Interpolation::Linear => Interpolation::Linear,
                gltf::animation::Interpolation::Step => Interpolation::Step,
                gltf::animation::Interpolation::CubicSpline => Interpolation::CubicSpline,
            };
            let reader = channel.reader(data);
            let label = format!("{name}: animation '{clip_name}', channel {}", channel.index());
            let times: Vec<f32> = reader.read_inputs().ok_or_else(|| Error::input(format!("{label}: the key times cannot be read")))?.collect();
            let values: Vec<[f32; 4]> = match reader.read_outputs().ok_or_else(|| Error::input(format!("{label}: the values cannot be read")))? {
                gltf::animation::util::ReadOutputs::Translations(v) | gltf::animation::util::ReadOutputs::Scales(v) => v.map(|[x, y, z]| [x, y, z, 0.0]).collect(),
                gltf::animation::util::ReadOutputs::Rotations(v) => v.into_f32().collect(),
                gltf::animation::util::ReadOutputs::MorphTargetWeights(_) => return Err(Error::internal("morph weights on a TRS channel")),
            };
            let per_key = if interpolation == Interpolation::CubicSpline { 3 } else { 1 };
            if times.is_empty() || values.len() != per_key * times.len() {
                return Err(Error::input(format!("{label}: {} key times for {} values ({} interpolation)", times.len(), values.len(), interpolation.gltf_name())));
            }
            if let Some(k) = (1..times.len()).find(|&k| !(times[k] > times[k - 1])) {
                return Err(Error::input(format!("{label}: key time {k} ({}) does not come after the one before ({})", times[k], times[k - 1])));
            }
            if !times[0].is_finite() || values.iter().flatten().any(|v| !v.is_finite()) {
                return Err(Error::input(format!("{label}: a key time or value is not finite")));
            }
            channels.push(Channel { node, property, interpolation, times, values });
        }
        if dropped > 0 {
            warnings.push(format!("{name}: animation '{clip_name}': {dropped} channels (morph targets, or nodes outside the skeleton) do not move the skin and are dropped"));
        }
        let duration = channels.iter().filter_map(|c| c.times.last()).fold(0.0f64, |a, &t| a.max(t.into()));
        clips.push(Clip { name: clip_name, duration, channels });
    }
    Ok(Rig { nodes, joints, inverse_bind, bind_from_import, skin_name: skin.name().map(str::to_owned), clips })
}

impl Rig {
    /// The local transform of every node at `time` seconds of `clip` (`None`: the rest pose).
    ///
    /// # Errors
    /// `Error::Input` for a clip index out of range or a non-finite time.
    pub fn local_transforms(&self, clip: Option<usize>, time: f64) -> Result<Vec<Transform>> {
        let mut locals: Vec<Transform> = self.nodes.iter().map(|n| n.rest).collect();
        let Some(c) = clip else { return Ok(locals) };
        let clip = self.clips.get(c).ok_or_else(|| Error::input(format!("clip {c} does not exist (the rig has {})", self.clips.len())))?;
        if !time.is_finite() {
            return Err(Error::input(format!("clip '{}': time {time} is not finite", clip.name)));
        }
        for channel in &clip.channels {
            let value = sample(channel, time);
            let local = &mut locals[channel.node];
            match channel.property {
                Property::Translation => local.translation = value.truncate(),
                Property::Scale => local.scale = value.truncate(),
                Property::Rotation => local.rotation = DQuat::from_vec4(value).normalize(),
            }
        }
        Ok(locals)
    }

    /// World matrices (#nodes) of the given local transforms.
    pub fn world_matrices(&self, locals: &[Transform]) -> Vec<DMat4> {
        let mut world: Vec<DMat4> = Vec::with_capacity(self.nodes.len());
        for (node, local) in self.nodes.iter().zip(locals) {
            let m = local.matrix();
            world.push(match node.parent {
                Some(p) => world[p] * m,
                None => m,
            });
        }
        world
    }

    /// #J skinning matrices `world(joint) * IBM * bind_from_import` at `time` of `clip` (`None`: rest).
    ///
    /// # Errors
    /// As `local_transforms`.
    pub fn skinning_matrices(&self, clip: Option<usize>, time: f64) -> Result<Vec<DMat4>> {
        let world = self.world_matrices(&self.local_transforms(clip, time)?);
        Ok(self.joints.iter().zip(&self.inverse_bind).map(|(&j, ibm)| world[j] * *ibm * self.bind_from_import).collect())
    }

    /// The index of the clip called `name`.
    pub fn clip_named(&self, name: &str) -> Option<usize> {
        self.clips.iter().position(|c| c.name == name)
    }
}

/// The value of `channel` at `time` (clamped to its first and last keys).
fn sample(channel: &Channel, time: f64) -> DVec4 {
    let times = &channel.times;
    let value = |k: usize| DVec4::from_array(channel.values[k].map(f64::from));
    let cubic = channel.interpolation == Interpolation::CubicSpline;
    let key_value = |k: usize| if cubic { value(3 * k + 1) } else { value(k) };
    let last = times.len() - 1;
    if time <= times[0] as f64 {
        return key_value(0);
    }
    if time >= times[last] as f64 {
        return key_value(last);
    }
    let k = times.partition_point(|&t| (t as f64) <= time) - 1;
    let (t0, t1) = (times[k] as f64, times[k + 1] as f64);
    let u = (time - t0) / (t1 - t0);
    match channel.interpolation {
        Interpolation::Step => key_value(k),
        Interpolation::Linear if channel.property == Property::Rotation => {
            let (a, b) = (DQuat::from_vec4(value(k)).normalize(), DQuat::from_vec4(value(k + 1)).normalize());
            DVec4::from(a.slerp(b, u))
        }
        Interpolation::Linear => value(k).lerp(value(k + 1), u),
        Interpolation::CubicSpline => {
            let dt = t1 - t0;
            let (u2, u3) = (u * u, u * u * u);
            let v0 = value(3 * k + 1);
            let out0 = value(3 * k + 2);
            let in1 = value(3 * (k + 1));
            let v1 = value(3 * (k + 1) + 1);
            v0 * (2.0 * u3 - 3.0 * u2 + 1.0) + out0 * (dt * (u3 - 2.0 * u2 + u)) + v1 * (-2.0 * u3 + 3.0 * u2) + in1 * (dt * (u3 - u2))
        }
    }
}

/// Linear-blend skinning: #V positions of `rest` (solver space) under the joint `matrices`
/// (`Rig::skinning_matrices`).
///
/// # Errors
/// `Error::Input` when `skin` does not have one entry per vertex or names a joint past `matrices`.
pub fn skin_positions(rest: &[DVec3], skin: &VertexSkin, matrices: &[DMat4]) -> Result<Vec<DVec3>> {
    if skin.joints.len() != rest.len() || skin.weights.len() != rest.len() {
        return Err(Error::input(format!("skinning: {} vertices but {} joint and {} weight entries", rest.len(), skin.joints.len(), skin.weights.len())));
    }
    rest.iter()
        .zip(skin.joints.iter().zip(&skin.weights))
        .enumerate()
        .map(|(v, (&p, (j, w)))| {
            let mut out = DVec3::ZERO;
            for k in 0..4 {
                if w[k] != 0.0 {
                    let m = matrices.get(j[k] as usize).ok_or_else(|| Error::input(format!("skinning: vertex {v} names joint {} of {}", j[k], matrices.len())))?;
                    out += m.transform_point3(p) * w[k] as f64;
                }
            }
            Ok(out)
        })
        .collect()
}
