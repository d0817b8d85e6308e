//! What is drawn: every visual of every link, as a mesh (tessellated primitive or mesh-file part)
//! fixed in its link, with its colour; and the link poses of a joint configuration.

use std::collections::HashMap;

use armsim_dynamics::{forward_kinematics, link_pose, Multibody, Workspace};
use armsim_model::{Geometry, RobotModel};
use nalgebra::{Matrix4, Vector3};

use crate::error::RenderError;
use crate::geometry::{box_mesh, capsule_mesh, cylinder_mesh, sphere_mesh, MeshCache, TriMesh};

/// The colour of a visual with no material colour (sRGB).
pub const DEFAULT_COLOR: [f32; 4] = [0.72, 0.74, 0.76, 1.0];

/// One thing to draw.
#[derive(Debug, Clone)]
pub struct Drawable {
    /// Index into [`RobotScene::meshes`].
    pub mesh: usize,
    /// The link it is fixed in (index into the model's links).
    pub link: usize,
    /// link_from_shape, with the mesh's scale applied last (shape-frame scaling).
    pub link_from_mesh: Matrix4<f64>,
    /// Colour, linear RGB (alpha is ignored: everything is drawn opaque).
    pub color: [f32; 4],
}

/// Simplified meshes by (mesh, tolerance's bits), shared between a scene's renderers.
pub(crate) type SimplifiedMeshes = std::sync::Arc<std::sync::Mutex<HashMap<(usize, u64), TriMesh>>>;

/// A robot ready to draw: the immutable part (meshes, drawables) of the scene.
pub struct RobotScene {
    /// Distinct meshes (primitives and mesh-file parts; a file used twice is stored once).
    pub meshes: Vec<TriMesh>,
    /// Everything drawn.
    pub drawables: Vec<Drawable>,
    /// Per mesh, its box in its own frame (`None`: no vertices).
    mesh_bounds: Vec<Option<([f32; 3], [f32; 3])>>,
    /// Per mesh, whether it was read from a file (else a tessellated primitive).
    from_file: Vec<bool>,
    /// Meshes simplified for drawing, shared by the scene's renderers ([`crate::simplify`]).
    simplified: SimplifiedMeshes,
    multibody: Multibody,
    joint_names: Vec<String>,
    end_effector: usize,
}

/// sRGB to linear, per channel.
pub fn srgb_to_linear(c: f32) -> f32 {
    if c <= 0.04045 {
        c / 12.92
    } else {
        ((c + 0.055) / 1.055).powf(2.4)
    }
}

fn linear_color(c: [f32; 4]) -> [f32; 4] {
    [
        srgb_to_linear(c[0].clamp(0.0, 1.0)),
        srgb_to_linear(c[1].clamp(0.0, 1.0)),
        srgb_to_linear(c[2].clamp(0.0, 1.0)),
        1.0,
    ]
}

fn iso_matrix(iso: &nalgebra::Isometry3<f64>) -> Matrix4<f64> {
    iso.to_homogeneous()
}

impl RobotScene {
    /// Per drawable, the largest distance of its mesh's vertices from the mesh frame's origin
    /// (over its box's corners) \[m\]; 0 for an empty mesh.
    pub(crate) fn drawable_radii(&self) -> Vec<f64> {
        self.drawables
            .iter()
            .map(|d| match self.mesh_bounds[d.mesh] {
                Some((lo, hi)) => (0..3)
                    .map(|k| (lo[k].abs().max(hi[k].abs()) as f64).powi(2))
                    .sum::<f64>()
                    .sqrt(),
                None => 0.0,
            })
            .collect()
    }

    /// Per drawable, its mesh's box in the mesh frame (lowest and highest corner) \[mesh units\];
    /// `None` for an empty mesh.
    pub(crate) fn drawable_boxes(&self) -> Vec<Option<crate::dirty::MeshBox>> {
        self.drawables
            .iter()
            .map(|d| {
                self.mesh_bounds[d.mesh]
                    .map(|(lo, hi)| (lo.map(|v| v as f64), hi.map(|v| v as f64)))
            })
            .collect()
    }

    /// Tessellates the primitives and reads the mesh files of `model`'s visuals (each file once).
    /// Colours: a mesh file's own material where it has one that is not an exporter's placeholder
    /// ([`crate::geometry::is_placeholder_material`]), else the URDF material, else the file's
    /// placeholder colour, else [`DEFAULT_COLOR`]. A mesh the URDF names that was not found is an
    /// error naming the link.
    pub fn new(model: &RobotModel) -> Result<Self, RenderError> {
        let mut meshes = Vec::new();
        let mut drawables = Vec::new();
        let mut cache = MeshCache::default();
        let mut file_meshes: HashMap<std::path::PathBuf, Vec<usize>> = HashMap::new();
        for (li, link) in model.links.iter().enumerate() {
            for shape in &link.visuals {
                let urdf_color = shape
                    .color
                    .map(|c| [c[0] as f32, c[1] as f32, c[2] as f32, c[3] as f32])
                    .unwrap_or(DEFAULT_COLOR);
                let base = iso_matrix(&shape.link_from_shape);
                let mut push = |mesh: usize, color: [f32; 4], scale: Vector3<f64>| {
                    drawables.push(Drawable {
                        mesh,
                        link: li,
                        link_from_mesh: base * Matrix4::new_nonuniform_scaling(&scale),
                        color: linear_color(color),
                    });
                };
                let one = Vector3::repeat(1.0);
                match &shape.geometry {
                    Geometry::Box { size } => {
                        meshes.push(box_mesh([size.x as f32, size.y as f32, size.z as f32]));
                        push(meshes.len() - 1, urdf_color, one);
                    }
                    Geometry::Cylinder { radius, length } => {
                        meshes.push(cylinder_mesh(*radius as f32, *length as f32));
                        push(meshes.len() - 1, urdf_color, one);
                    }
                    Geometry::Capsule { radius, length } => {
                        meshes.push(capsule_mesh(*radius as f32, *length as f32));
                        push(meshes.len() - 1, urdf_color, one);
                    }
                    Geometry::Sphere { radius } => {
                        meshes.push(sphere_mesh(*radius as f32));
                        push(meshes.len() - 1, urdf_color, one);
                    }
                    Geometry::Mesh { uri, path, scale } => {
                        let Some(path) = path else {
                            return Err(RenderError::MissingMesh {
                                link: link.name.clone(),
                                uri: uri.clone(),
                            });
                        };
                        let parts = cache.load(path)?;
                        let ids = file_meshes.entry(path.clone()).or_insert_with(|| {
                            parts
                                .iter()
                                .map(|p| {
                                    meshes.push(p.mesh.clone());
                                    meshes.len() - 1
                                })
                                .collect()
                        });
                        for (part, &id) in parts.iter().zip(ids.iter()) {
                            let color = match (part.color, shape.color.is_some()) {
                                (Some(_), true) if part.placeholder => urdf_color,
                                (Some(c), _) => c,
                                (None, _) => urdf_color,
                            };
                            push(id, color, *scale);
                        }
                    }
                }
            }
        }
        let multibody = Multibody::new(model, Vector3::zeros());
        let mut from_file = vec![false; meshes.len()];
        for &m in file_meshes.values().flatten() {
            from_file[m] = true;
        }
        Ok(RobotScene {
            mesh_bounds: meshes.iter().map(TriMesh::bounds).collect(),
            from_file,
            simplified: Default::default(),
            meshes,
            drawables,
            multibody,
            joint_names: model.joints.iter().map(|j| j.name.clone()).collect(),
            end_effector: model
                .link_index(model.default_end_effector())
                .unwrap_or(model.links.len().saturating_sub(1)),
        })
    }

    /// Whether mesh `m` was read from a file (else it is a tessellated primitive).
    pub(crate) fn is_from_file(&self, m: usize) -> bool {
        self.from_file.get(m).copied().unwrap_or(false)
    }

    /// The scene's cache of simplified meshes.
    pub(crate) fn simplified(&self) -> SimplifiedMeshes {
        self.simplified.clone()
    }

    /// The joints, in the order of a configuration vector.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// The world position of the end effector (the URDF's last link of its longest chain) at `q`
    /// \[m\].
    pub fn end_effector_position(&self, ws: &mut Workspace, q: &[f64]) -> Vector3<f64> {
        forward_kinematics(&self.multibody, ws, q);
        link_pose(&self.multibody, ws, self.end_effector).pos
    }

    /// A fresh workspace for [`RobotScene::pose`].
    pub fn workspace(&self) -> Workspace {
        self.multibody.workspace()
    }

    /// world_from_mesh of every drawable at configuration `q` (one entry per joint) into `out`.
    pub fn pose(&self, ws: &mut Workspace, q: &[f64], out: &mut Vec<Matrix4<f64>>) {
        forward_kinematics(&self.multibody, ws, q);
        out.clear();
        // No per-frame cache of link poses: one compose per drawable is cheaper than allocating.
        for d in &self.drawables {
            let t = link_pose(&self.multibody, ws, d.link);
            let mut world_from_link = Matrix4::identity();
            world_from_link
                .fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&t.rot);
            world_from_link
                .fixed_view_mut::<3, 1>(0, 3)
                .copy_from(&t.pos);
            out.push(world_from_link * d.link_from_mesh);
        }
    }

    /// Bounds of the drawables posed by `world_from_mesh`, from the corners of each mesh's box;
    /// `None` when there is nothing to draw.
    pub fn bounds(&self, world_from_mesh: &[Matrix4<f64>]) -> Option<Bounds> {
        let mut lo = Vector3::repeat(f64::INFINITY);
        let mut hi = Vector3::repeat(f64::NEG_INFINITY);
        let mut any = false;
        for (d, m) in self.drawables.iter().zip(world_from_mesh) {
            let Some((a, b)) = self.mesh_bounds[d.mesh] else {
                continue;
            };
            any = true;
            for k in 0..8 {
                let c = Vector3::new(
                    if k & 1 == 0 { a[0] } else { b[0] } as f64,
                    if k & 2 == 0 { a[1] } else { b[1] } as f64,
                    if k & 4 == 0 { a[2] } else { b[2] } as f64,
                );
                let w = m.transform_point(&c.into()).coords;
                lo = lo.inf(&w);
                hi = hi.sup(&w);
            }
        }
        any.then(|| Bounds {
            lo: lo.into(),
            hi: hi.into(),
        })
    }
}

/// World axis-aligned bounds \[m\].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lowest corner.
    pub lo: [f64; 3],
    /// Highest corner.
    pub hi: [f64; 3],
}
