//! Triangle meshes on the CPU: tessellated primitives and meshes read from STL, COLLADA and OBJ
//! files (through `mesh-loader`), shared by path.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::error::RenderError;

/// One vertex: position \[m\] and unit normal, in the shape's frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Position \[m\].
    pub position: [f32; 3],
    /// Unit normal.
    pub normal: [f32; 3],
}

/// An indexed triangle list.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TriMesh {
    /// Vertices.
    pub vertices: Vec<Vertex>,
    /// Three indices per triangle, counter-clockwise seen from outside.
    pub indices: Vec<u32>,
}

impl TriMesh {
    /// Axis-aligned bounds (min, max) of the vertices; `None` when empty.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let first = self.vertices.first()?.position;
        let (mut lo, mut hi) = (first, first);
        for v in &self.vertices {
            for k in 0..3 {
                lo[k] = lo[k].min(v.position[k]);
                hi[k] = hi[k].max(v.position[k]);
            }
        }
        Some((lo, hi))
    }

    fn push_quad(&mut self, corners: [[f32; 3]; 4], normal: [f32; 3]) {
        let base = self.vertices.len() as u32;
        for position in corners {
            self.vertices.push(Vertex { position, normal });
        }
        self.indices
            .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }
}

/// Segments around the circumference of cylinders, spheres and capsules.
pub const ROUND_SEGMENTS: u32 = 40;

/// A box of full side lengths `size`, centred on the origin, flat faces.
pub fn box_mesh(size: [f32; 3]) -> TriMesh {
    let [hx, hy, hz] = size.map(|s| s * 0.5);
    let mut m = TriMesh::default();
    // +x, -x, +y, -y, +z, -z; corners counter-clockwise seen from outside.
    m.push_quad(
        [[hx, -hy, -hz], [hx, hy, -hz], [hx, hy, hz], [hx, -hy, hz]],
        [1.0, 0.0, 0.0],
    );
    m.push_quad(
        [
            [-hx, hy, -hz],
            [-hx, -hy, -hz],
            [-hx, -hy, hz],
            [-hx, hy, hz],
        ],
        [-1.0, 0.0, 0.0],
    );
    m.push_quad(
        [[hx, hy, -hz], [-hx, hy, -hz], [-hx, hy, hz], [hx, hy, hz]],
        [0.0, 1.0, 0.0],
    );
    m.push_quad(
        [
            [-hx, -hy, -hz],
            [hx, -hy, -hz],
            [hx, -hy, hz],
            [-hx, -hy, hz],
        ],
        [0.0, -1.0, 0.0],
    );
    m.push_quad(
        [[-hx, -hy, hz], [hx, -hy, hz], [hx, hy, hz], [-hx, hy, hz]],
        [0.0, 0.0, 1.0],
    );
    m.push_quad(
        [
            [-hx, hy, -hz],
            [hx, hy, -hz],
            [hx, -hy, -hz],
            [-hx, -hy, -hz],
        ],
        [0.0, 0.0, -1.0],
    );
    m
}

/// A cylinder along z of `radius` and `length`, centred on the origin, with flat caps.
pub fn cylinder_mesh(radius: f32, length: f32) -> TriMesh {
    let n = ROUND_SEGMENTS;
    let h = length * 0.5;
    let mut m = TriMesh::default();
    let ring = |i: u32| {
        let a = std::f32::consts::TAU * i as f32 / n as f32;
        (a.cos(), a.sin())
    };
    // Side: two vertices per segment edge, smooth normals.
    for i in 0..=n {
        let (c, s) = ring(i);
        for z in [-h, h] {
            m.vertices.push(Vertex {
                position: [radius * c, radius * s, z],
                normal: [c, s, 0.0],
            });
        }
    }
    for i in 0..n {
        let a = 2 * i;
        m.indices
            .extend_from_slice(&[a, a + 2, a + 3, a, a + 3, a + 1]);
    }
    // Caps: a centre and a ring each.
    for (z, nz) in [(h, 1.0f32), (-h, -1.0f32)] {
        let centre = m.vertices.len() as u32;
        m.vertices.push(Vertex {
            position: [0.0, 0.0, z],
            normal: [0.0, 0.0, nz],
        });
        for i in 0..n {
            let (c, s) = ring(i);
            m.vertices.push(Vertex {
                position: [radius * c, radius * s, z],
                normal: [0.0, 0.0, nz],
            });
        }
        for i in 0..n {
            let a = centre + 1 + i;
            let b = centre + 1 + (i + 1) % n;
            if nz > 0.0 {
                m.indices.extend_from_slice(&[centre, a, b]);
            } else {
                m.indices.extend_from_slice(&[centre, b, a]);
            }
        }
    }
    m
}

/// A sphere of `radius` on the origin; with `stretch` > 0 the upper hemisphere moves up and the
/// lower one down by `stretch / 2`, and the band between the two copies of the equator is the side
/// of a cylinder (a capsule).
fn sphere_like(radius: f32, stretch: f32) -> TriMesh {
    let n = ROUND_SEGMENTS;
    let rings = n / 2; // even: ring rings/2 is the equator
    let mut m = TriMesh::default();
    for row in 0..=rings + 1 {
        let (r, dz) = if row <= rings / 2 {
            (row, stretch * 0.5)
        } else {
            (row - 1, -stretch * 0.5)
        };
        let polar = std::f32::consts::PI * r as f32 / rings as f32;
        let (sp, cp) = polar.sin_cos();
        for i in 0..=n {
            let a = std::f32::consts::TAU * i as f32 / n as f32;
            let (s, c) = a.sin_cos();
            let normal = [sp * c, sp * s, cp];
            m.vertices.push(Vertex {
                position: [radius * normal[0], radius * normal[1], radius * cp + dz],
                normal,
            });
        }
    }
    let row = n + 1;
    for r in 0..=rings {
        for i in 0..n {
            let a = r * row + i;
            let b = a + row;
            m.indices.extend_from_slice(&[a, b, b + 1, a, b + 1, a + 1]);
        }
    }
    m
}

/// A UV sphere of `radius` on the origin.
pub fn sphere_mesh(radius: f32) -> TriMesh {
    sphere_like(radius, 0.0)
}

/// A capsule along z: a cylinder of `radius` and `length` with hemispherical ends.
pub fn capsule_mesh(radius: f32, length: f32) -> TriMesh {
    sphere_like(radius, length)
}

/// One part of a mesh file with its own material colour (linear RGBA), when the file gives one.
#[derive(Debug, Clone)]
pub struct SubMesh {
    /// The triangles, scale not applied.
    pub mesh: TriMesh,
    /// The file's diffuse colour for this part, sRGB RGBA as written.
    pub color: Option<[f32; 4]>,
    /// The part's material is an exporter's placeholder ([`is_placeholder_material`]): a colour the
    /// URDF gives wins over it.
    pub placeholder: bool,
}

/// Material names exporters give when the modeller chose none: Blender's `None` and `Material`
/// (and `Material.001` …), assimp's `DefaultMaterial`, `default`, and no name.
const PLACEHOLDER_NAMES: [&str; 4] = ["none", "material", "defaultmaterial", "default"];

/// Whether a mesh file's material is a placeholder rather than a colour someone chose: its name is
/// an exporter's default ([`PLACEHOLDER_NAMES`], case-insensitive, with Blender's `.NNN` suffix), or
/// its diffuse colour is a neutral grey (r = g = b), which is what those defaults are (Blender's
/// 0.8, 0.64). pybullet reads URDF colours over such files, and a URDF author who wrote a colour
/// expects to see it.
pub fn is_placeholder_material(name: &str, diffuse: Option<[f32; 4]>) -> bool {
    let lower = name.trim().to_ascii_lowercase();
    let base = match lower.rsplit_once('.') {
        Some((b, n)) if !n.is_empty() && n.chars().all(|c| c.is_ascii_digit()) => b,
        _ => lower.as_str(),
    };
    let named = base.is_empty() || PLACEHOLDER_NAMES.contains(&base);
    let grey = diffuse.is_some_and(|c| (c[0] - c[1]).abs() < 1e-6 && (c[1] - c[2]).abs() < 1e-6);
    named || grey
}

/// A mesh file's parts.
pub type MeshFile = Arc<Vec<SubMesh>>;

/// Loads each mesh file once and hands out shared copies.
#[derive(Default)]
pub struct MeshCache {
    files: HashMap<PathBuf, MeshFile>,
}

impl MeshCache {
    /// The parts of `path` (STL, DAE or OBJ), read on first use.
    pub fn load(&mut self, path: &Path) -> Result<MeshFile, RenderError> {
        if let Some(m) = self.files.get(path) {
            return Ok(m.clone());
        }
        let parts = Arc::new(read_mesh_file(path)?);
        self.files.insert(path.to_path_buf(), parts.clone());
        Ok(parts)
    }

    /// How many distinct files were read.
    pub fn len(&self) -> usize {
        self.files.len()
    }

    /// Whether no file was read.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }
}

fn read_mesh_file(path: &Path) -> Result<Vec<SubMesh>, RenderError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if !matches!(ext.as_str(), "stl" | "dae" | "obj") {
        return Err(RenderError::Mesh {
            path: path.to_path_buf(),
            message: format!(
                "unsupported mesh format `.{ext}`: expected .stl, .dae (COLLADA) or .obj"
            ),
        });
    }
    // A regular file of bounded size: the loader reads it whole.
    armsim_output::limits::regular_file_size(path, armsim_output::limits::MAX_MESH_BYTES).map_err(
        |message| RenderError::Mesh {
            path: path.to_path_buf(),
            message,
        },
    )?;
    let scene = mesh_loader::Loader::default()
        .merge_meshes(false)
        .load(path)
        .map_err(|e| RenderError::Mesh {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
    let mut parts = Vec::new();
    for (i, mesh) in scene.meshes.iter().enumerate() {
        let material = scene.materials.get(i);
        let color = material
            .and_then(|m| m.color.diffuse)
            .filter(|c| c.iter().all(|x| x.is_finite()));
        let placeholder = is_placeholder_material(material.map_or("", |m| m.name.as_str()), color);
        let tri = convert(mesh).map_err(|message| RenderError::Mesh {
            path: path.to_path_buf(),
            message: format!("part {i} (`{}`): {message}", mesh.name),
        })?;
        if !tri.indices.is_empty() {
            parts.push(SubMesh {
                mesh: tri,
                color,
                placeholder,
            });
        }
    }
    if parts.is_empty() {
        return Err(RenderError::Mesh {
            path: path.to_path_buf(),
            message: "the file holds no triangles".into(),
        });
    }
    Ok(parts)
}

/// mesh-loader's mesh into ours. Uses the file's normals where there is one per vertex; otherwise
/// flat normals per triangle (vertices are then split per face).
fn convert(mesh: &mesh_loader::Mesh) -> Result<TriMesh, String> {
    let nv = mesh.vertices.len();
    if mesh.vertices.iter().flatten().any(|x| !x.is_finite()) {
        return Err("non-finite vertex coordinate".into());
    }
    if let Some(f) = mesh
        .faces
        .iter()
        .find(|f| f.iter().any(|&i| i as usize >= nv))
    {
        return Err(format!(
            "face {f:?} refers to a vertex beyond the {nv} vertices"
        ));
    }
    let good_normals = mesh.normals.len() == nv
        && mesh.normals.iter().all(|n| {
            n.iter().all(|x| x.is_finite()) && (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]) > 1e-12
        });
    let mut out = TriMesh::default();
    if good_normals {
        out.vertices = mesh
            .vertices
            .iter()
            .zip(&mesh.normals)
            .map(|(p, n)| Vertex {
                position: *p,
                normal: normalize(*n),
            })
            .collect();
        out.indices = mesh.faces.iter().flatten().copied().collect();
    } else {
        for f in &mesh.faces {
            let [a, b, c] = f.map(|i| mesh.vertices[i as usize]);
            let n = cross(sub(b, a), sub(c, a));
            if dot(n, n) <= 0.0 {
                continue; // degenerate triangle
            }
            let normal = normalize(n);
            let base = out.vertices.len() as u32;
            for position in [a, b, c] {
                out.vertices.push(Vertex { position, normal });
            }
            out.indices.extend_from_slice(&[base, base + 1, base + 2]);
        }
    }
    Ok(out)
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn normalize(a: [f32; 3]) -> [f32; 3] {
    let l = dot(a, a).sqrt();
    [a[0] / l, a[1] / l, a[2] / l]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Signed volume by the divergence theorem: positive iff the triangles wind outwards.
    fn volume(m: &TriMesh) -> f64 {
        m.indices
            .chunks(3)
            .map(|t| {
                let [a, b, c] =
                    [0, 1, 2].map(|k| m.vertices[t[k] as usize].position.map(f64::from));
                (a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0])
                    + a[2] * (b[0] * c[1] - b[1] * c[0]))
                    / 6.0
            })
            .sum()
    }

    #[test]
    fn primitives_are_closed_outward_and_of_the_right_volume() {
        // Closed forms; the tessellation's inscribed polygon of n sides has area n/2 r² sin(2π/n),
        // so round shapes fall short of the exact volume by ~ (2π/n)²/6 = 0.4% at n = 40.
        let n = ROUND_SEGMENTS as f64;
        let poly = n / 2.0 * (std::f64::consts::TAU / n).sin() / std::f64::consts::PI;
        let b = box_mesh([0.2, 0.3, 0.5]);
        assert!((volume(&b) - 0.03).abs() < 1e-7, "{}", volume(&b));
        let c = cylinder_mesh(0.1, 0.4);
        let exact = std::f64::consts::PI * 0.01 * 0.4 * poly;
        assert!(
            (volume(&c) - exact).abs() < 1e-6 * exact,
            "{} {}",
            volume(&c),
            exact
        );
        let s = sphere_mesh(0.1);
        let sv = 4.0 / 3.0 * std::f64::consts::PI * 1e-3;
        assert!(volume(&s) > 0.97 * sv && volume(&s) < sv, "{}", volume(&s));
        let cap = capsule_mesh(0.1, 0.4);
        let cv = sv + std::f64::consts::PI * 0.01 * 0.4;
        assert!(
            volume(&cap) > 0.97 * cv && volume(&cap) < cv,
            "{}",
            volume(&cap)
        );
        for m in [&b, &c, &s, &cap] {
            for v in &m.vertices {
                let l = dot(v.normal, v.normal);
                assert!((l - 1.0).abs() < 1e-5);
            }
        }
        let (lo, hi) = b.bounds().unwrap();
        assert_eq!((lo, hi), ([-0.1, -0.15, -0.25], [0.1, 0.15, 0.25]));
    }

    #[test]
    fn unknown_formats_and_missing_files_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let ply = dir.path().join("part.ply");
        std::fs::write(&ply, "ply\n").unwrap();
        let e = MeshCache::default().load(&ply).unwrap_err().to_string();
        assert!(e.contains("part.ply") && e.contains(".stl"), "{e}");
        let missing = dir.path().join("gone.stl");
        let e = MeshCache::default().load(&missing).unwrap_err().to_string();
        assert!(e.contains("gone.stl"), "{e}");
        let bad = dir.path().join("bad.obj");
        std::fs::write(&bad, "v 0 0 0\nf 1 2 3\n").unwrap();
        let e = MeshCache::default().load(&bad).unwrap_err().to_string();
        assert!(e.contains("bad.obj"), "{e}");
    }
}
