//! Mesh simplification for drawing: quadric-error edge collapses (Garland and Heckbert, 1997), each
//! vertex collapsing onto a neighbour, so that every vertex left is one of the mesh's own, with its
//! own normal.
//!
//! A vertex carries the planes of the faces around it as a quadric, Q(p) = Σ (n·p + d)², and a
//! collapse of `a` onto `b` sums their quadrics; it is taken while √Q(b) is within the tolerance,
//! cheapest first. Q(b) is at least the squared distance from `b` to each plane summed into it,
//! so **every vertex left lies within the tolerance of the plane of every original face merged
//! into it**. A collapse is refused where it would fold a face over (its normal turning by more
//! than 60°), leave a face of no area, or join two sheets at a vertex (the link condition).
//! Vertices on an open edge, on an edge of more than two faces, or where a crease splits the
//! mesh's vertices (one position, two normals) do not move, so outlines and creases stay exactly
//! where they were and no crack opens. A flat-shaded mesh (an STL: three vertices per triangle,
//! each with the triangle's normal) is welded by position instead, simplified the same way, and
//! flat-shaded again from its new faces.
//!
//! The renderer picks the tolerance from the frame so that it is a fraction of a pixel
//! ([`crate::RenderOptions::detail_px`]) and simplifies only meshes read from files: a primitive
//! is tessellated for drawing already and draws as tessellated.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

use crate::geometry::{TriMesh, Vertex};

/// A symmetric 4×4 quadric, its upper triangle row by row.
type Quadric = [f64; 10];

/// The collapses to try, cheapest first: (cost's bits, from, onto, from's stamp, onto's stamp).
type Candidates = BinaryHeap<Reverse<(u64, u32, u32, u32, u32)>>;

fn plane_quadric(n: [f64; 3], d: f64) -> Quadric {
    let p = [n[0], n[1], n[2], d];
    let mut q = [0.0; 10];
    let mut k = 0;
    for i in 0..4 {
        for j in i..4 {
            q[k] = p[i] * p[j];
            k += 1;
        }
    }
    q
}

/// Q(p) for the point p (w = 1).
fn evaluate(q: &Quadric, p: [f64; 3]) -> f64 {
    let v = [p[0], p[1], p[2], 1.0];
    let mut sum = 0.0;
    let mut k = 0;
    for i in 0..4 {
        for j in i..4 {
            let term = q[k] * v[i] * v[j];
            sum += if i == j { term } else { 2.0 * term };
            k += 1;
        }
    }
    // Rounding can leave a hair below 0 (then +0, whose bits order as the heap needs); a
    // position that is not finite never collapses.
    if sum.is_nan() {
        f64::INFINITY
    } else if sum > 0.0 {
        sum
    } else {
        0.0
    }
}

fn add(a: &Quadric, b: &Quadric) -> Quadric {
    std::array::from_fn(|k| a[k] + b[k])
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The face normal, not normalised (its length is twice the area).
fn face_normal(p: [[f64; 3]; 3]) -> [f64; 3] {
    cross(sub(p[1], p[0]), sub(p[2], p[0]))
}

/// The working mesh: vertices merged where position and normal are equal, faces over them.
struct Work {
    vertices: Vec<Vertex>,
    positions: Vec<[f64; 3]>,
    faces: Vec<[u32; 3]>,
    face_alive: Vec<bool>,
    vertex_faces: Vec<Vec<u32>>,
    alive: Vec<bool>,
    locked: Vec<bool>,
    quadrics: Vec<Quadric>,
    stamps: Vec<u32>,
}

/// `mesh` simplified to within `tolerance` (in the mesh's own units; see the module). A tolerance
/// that is not positive and finite, or a mesh that loses no face, comes back unchanged.
pub fn decimate(mesh: &TriMesh, tolerance: f64) -> TriMesh {
    if !(tolerance.is_finite() && tolerance > 0.0) || mesh.indices.len() < 3 {
        return mesh.clone();
    }
    let flat = is_flat(mesh);
    let mut w = Work::new(mesh, flat);
    let limit = tolerance * tolerance;
    let mut heap = Candidates::new();
    for a in 0..w.vertices.len() as u32 {
        w.push_candidates(a, &mut heap);
    }
    let mut collapsed = 0usize;
    while let Some(Reverse((cost, a, b, sa, sb))) = heap.pop() {
        if f64::from_bits(cost) > limit {
            break;
        }
        let (ai, bi) = (a as usize, b as usize);
        if !w.alive[ai] || !w.alive[bi] || w.stamps[ai] != sa || w.stamps[bi] != sb {
            continue;
        }
        if w.can_collapse(a, b) {
            w.collapse(a, b);
            collapsed += 1;
            w.push_candidates(b, &mut heap);
            for n in w.neighbours(b) {
                w.push_candidates(n, &mut heap);
            }
        }
    }
    if collapsed == 0 {
        return mesh.clone();
    }
    w.into_mesh(flat)
}

/// Whether `mesh` is flat-shaded: three vertices of its own per triangle, each with the
/// triangle's normal (an STL's, or a file without normals).
fn is_flat(mesh: &TriMesh) -> bool {
    mesh.indices.len() == mesh.vertices.len()
        && mesh.indices.chunks_exact(3).all(|t| {
            let n = mesh.vertices[t[0] as usize].normal;
            t.iter().all(|&i| mesh.vertices[i as usize].normal == n)
        })
}

impl Work {
    /// The working mesh of `mesh`: a flat-shaded one welded by position alone (its normals come
    /// from its faces), any other by position and normal.
    fn new(mesh: &TriMesh, flat: bool) -> Work {
        let mut index: HashMap<[u32; 6], u32> = HashMap::new();
        let mut vertices = Vec::new();
        let remap: Vec<u32> = mesh
            .vertices
            .iter()
            .map(|v| {
                let key: [u32; 6] = std::array::from_fn(|k| {
                    if k < 3 {
                        v.position[k].to_bits()
                    } else if flat {
                        0
                    } else {
                        v.normal[k - 3].to_bits()
                    }
                });
                *index.entry(key).or_insert_with(|| {
                    vertices.push(*v);
                    vertices.len() as u32 - 1
                })
            })
            .collect();
        let faces: Vec<[u32; 3]> = mesh
            .indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]].map(|i| remap[i as usize]))
            .filter(|f| f[0] != f[1] && f[1] != f[2] && f[0] != f[2])
            .collect();
        let positions: Vec<[f64; 3]> = vertices.iter().map(|v| v.position.map(f64::from)).collect();
        let n = vertices.len();
        let mut vertex_faces = vec![Vec::new(); n];
        let mut quadrics = vec![[0.0; 10]; n];
        let mut edges: HashMap<(u32, u32), u32> = HashMap::new();
        for (fi, f) in faces.iter().enumerate() {
            let normal = face_normal(f.map(|i| positions[i as usize]));
            let length = dot(normal, normal).sqrt();
            let q = if length > 0.0 {
                let n = normal.map(|c| c / length);
                plane_quadric(n, -dot(n, positions[f[0] as usize]))
            } else {
                [0.0; 10]
            };
            for k in 0..3 {
                let (a, b) = (f[k], f[(k + 1) % 3]);
                vertex_faces[a as usize].push(fi as u32);
                quadrics[a as usize] = add(&quadrics[a as usize], &q);
                *edges.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        // An edge of one face (an outline) or of more than two, and a position shared by vertices
        // of different normals (a crease), hold their vertices in place.
        let mut locked = vec![false; n];
        for (&(a, b), &count) in &edges {
            if count != 2 {
                locked[a as usize] = true;
                locked[b as usize] = true;
            }
        }
        let mut places: HashMap<[u32; 3], u32> = HashMap::new();
        for v in &vertices {
            *places.entry(v.position.map(f32::to_bits)).or_insert(0) += 1;
        }
        for (i, v) in vertices.iter().enumerate() {
            if places[&v.position.map(f32::to_bits)] > 1 {
                locked[i] = true;
            }
        }
        // (A flat-shaded mesh is welded by position, so it has no such vertices: its creases are
        // kept by the quadrics, which make leaving a sharp edge cost the distance from it.)
        Work {
            face_alive: vec![true; faces.len()],
            alive: vec![true; n],
            stamps: vec![0; n],
            vertices,
            positions,
            faces,
            vertex_faces,
            locked,
            quadrics,
        }
    }

    /// The live vertices that share a live face with `v`, in ascending order.
    fn neighbours(&self, v: u32) -> Vec<u32> {
        let mut out: Vec<u32> = self.vertex_faces[v as usize]
            .iter()
            .filter(|&&f| self.face_alive[f as usize])
            .flat_map(|&f| self.faces[f as usize])
            .filter(|&u| u != v)
            .collect();
        out.sort_unstable();
        out.dedup();
        out
    }

    /// Pushes the collapse of `a` onto each of its neighbours, with its cost.
    fn push_candidates(&self, a: u32, heap: &mut Candidates) {
        let ai = a as usize;
        if !self.alive[ai] || self.locked[ai] {
            return;
        }
        for b in self.neighbours(a) {
            let bi = b as usize;
            let q = add(&self.quadrics[ai], &self.quadrics[bi]);
            let cost = evaluate(&q, self.positions[bi]);
            heap.push(Reverse((
                cost.to_bits(),
                a,
                b,
                self.stamps[ai],
                self.stamps[bi],
            )));
        }
    }

    /// Whether `a` may collapse onto `b`: the link condition, and no face around `a` folded over
    /// or left without area.
    fn can_collapse(&self, a: u32, b: u32) -> bool {
        let shared: Vec<u32> = self.vertex_faces[a as usize]
            .iter()
            .copied()
            .filter(|&f| self.face_alive[f as usize] && self.faces[f as usize].contains(&b))
            .collect();
        if shared.is_empty() {
            return false;
        }
        // The link condition: a and b's common neighbours are the third corners of their shared
        // faces, and nothing else.
        let mut opposite: Vec<u32> = shared
            .iter()
            .flat_map(|&f| self.faces[f as usize])
            .filter(|&u| u != a && u != b)
            .collect();
        opposite.sort_unstable();
        opposite.dedup();
        let nb = self.neighbours(b);
        let common: Vec<u32> = self
            .neighbours(a)
            .into_iter()
            .filter(|u| *u != b && nb.binary_search(u).is_ok())
            .collect();
        if common != opposite {
            return false;
        }
        let pb = self.positions[b as usize];
        self.vertex_faces[a as usize].iter().all(|&f| {
            let face = self.faces[f as usize];
            if !self.face_alive[f as usize] || face.contains(&b) {
                return true;
            }
            let before = face.map(|i| self.positions[i as usize]);
            let after = face.map(|i| {
                if i == a {
                    pb
                } else {
                    self.positions[i as usize]
                }
            });
            let (n0, n1) = (face_normal(before), face_normal(after));
            let (l0, l1) = (dot(n0, n0).sqrt(), dot(n1, n1).sqrt());
            l1 > 1e-12 * (1.0 + l0) && dot(n0, n1) > 0.5 * l0 * l1
        })
    }

    fn collapse(&mut self, a: u32, b: u32) {
        let (ai, bi) = (a as usize, b as usize);
        let faces = std::mem::take(&mut self.vertex_faces[ai]);
        for &f in &faces {
            let fi = f as usize;
            if !self.face_alive[fi] {
                continue;
            }
            if self.faces[fi].contains(&b) {
                self.face_alive[fi] = false;
            } else {
                for c in self.faces[fi].iter_mut() {
                    if *c == a {
                        *c = b;
                    }
                }
                self.vertex_faces[bi].push(f);
            }
        }
        self.quadrics[bi] = add(&self.quadrics[bi], &self.quadrics[ai]);
        self.alive[ai] = false;
        self.stamps[bi] += 1;
        for n in self.neighbours(b) {
            self.stamps[n as usize] += 1;
        }
    }

    /// The live faces in their first order, over the vertices they use, numbered in order of use;
    /// flat-shaded, three vertices of its own per face with the face's normal.
    fn into_mesh(self, flat: bool) -> TriMesh {
        let mut number = vec![u32::MAX; self.vertices.len()];
        let mut vertices = Vec::new();
        let mut indices = Vec::new();
        for (f, alive) in self.faces.iter().zip(&self.face_alive) {
            if !alive {
                continue;
            }
            if flat {
                let n = face_normal(f.map(|i| self.positions[i as usize]));
                let length = dot(n, n).sqrt().max(f64::MIN_POSITIVE);
                let normal = n.map(|c| (c / length) as f32);
                for &v in f {
                    indices.push(vertices.len() as u32);
                    vertices.push(Vertex {
                        position: self.vertices[v as usize].position,
                        normal,
                    });
                }
                continue;
            }
            for &v in f {
                if number[v as usize] == u32::MAX {
                    number[v as usize] = vertices.len() as u32;
                    vertices.push(self.vertices[v as usize]);
                }
                indices.push(number[v as usize]);
            }
        }
        TriMesh { vertices, indices }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A UV sphere of radius `r`, `n` segments around and `n / 2` rings, smooth normals, its seam
    /// and poles welded (one vertex per place), so that it is closed.
    fn sphere(r: f32, n: usize) -> TriMesh {
        let rings = n / 2;
        let mut vertices = vec![Vertex {
            position: [0.0, 0.0, r],
            normal: [0.0, 0.0, 1.0],
        }];
        for i in 1..rings {
            let theta = std::f32::consts::PI * i as f32 / rings as f32;
            for j in 0..n {
                let phi = 2.0 * std::f32::consts::PI * j as f32 / n as f32;
                let normal = [
                    theta.sin() * phi.cos(),
                    theta.sin() * phi.sin(),
                    theta.cos(),
                ];
                vertices.push(Vertex {
                    position: normal.map(|c| c * r),
                    normal,
                });
            }
        }
        vertices.push(Vertex {
            position: [0.0, 0.0, -r],
            normal: [0.0, 0.0, -1.0],
        });
        let ring = |i: usize, j: usize| (1 + (i - 1) * n + j % n) as u32;
        let south = vertices.len() as u32 - 1;
        let mut indices = Vec::new();
        for j in 0..n {
            indices.extend_from_slice(&[0, ring(1, j), ring(1, j + 1)]);
            indices.extend_from_slice(&[south, ring(rings - 1, j + 1), ring(rings - 1, j)]);
        }
        for i in 1..rings - 1 {
            for j in 0..n {
                let (a, b, c, d) = (
                    ring(i, j),
                    ring(i + 1, j),
                    ring(i, j + 1),
                    ring(i + 1, j + 1),
                );
                indices.extend_from_slice(&[a, b, c, c, b, d]);
            }
        }
        TriMesh { vertices, indices }
    }

    fn area(m: &TriMesh) -> f64 {
        m.indices
            .chunks_exact(3)
            .map(|t| {
                let p = [t[0], t[1], t[2]].map(|i| m.vertices[i as usize].position.map(f64::from));
                let n = face_normal(p);
                0.5 * dot(n, n).sqrt()
            })
            .sum()
    }

    /// A flat square split into 2 × 40 × 40 triangles collapses to a few: its planes are one, so
    /// every collapse costs nothing, but its outline's vertices do not move, so the area (1 m²)
    /// and the outline stay, and every vertex left is one of the square's own.
    #[test]
    fn a_flat_square_collapses_to_its_outline() {
        let n = 40;
        let mut mesh = TriMesh::default();
        for i in 0..=n {
            for j in 0..=n {
                mesh.vertices.push(Vertex {
                    position: [i as f32 / n as f32, j as f32 / n as f32, 0.0],
                    normal: [0.0, 0.0, 1.0],
                });
            }
        }
        for i in 0..n as u32 {
            for j in 0..n as u32 {
                let a = i * (n as u32 + 1) + j;
                let b = a + n as u32 + 1;
                mesh.indices
                    .extend_from_slice(&[a, b, a + 1, a + 1, b, b + 1]);
            }
        }
        let out = decimate(&mesh, 1e-6);
        let (before, after) = (mesh.indices.len() / 3, out.indices.len() / 3);
        eprintln!("{before} -> {after} triangles");
        // The outline has 4n vertices, all kept; a fan over them needs about 4n - 2 triangles.
        assert!(
            after <= 4 * n + 2 && after * 10 < before,
            "{before} -> {after}"
        );
        assert!((area(&out) - 1.0).abs() < 1e-9, "area {}", area(&out));
        for v in &out.vertices {
            assert!(
                mesh.vertices.contains(v),
                "{v:?} is not one of the square's"
            );
        }
        let on_outline = |p: [f32; 3]| p[0] == 0.0 || p[0] == 1.0 || p[1] == 0.0 || p[1] == 1.0;
        let kept = out
            .vertices
            .iter()
            .filter(|v| on_outline(v.position))
            .count();
        assert_eq!(kept, 4 * n, "outline vertices kept");
    }

    /// A dense sphere of radius 0.1 simplified to 1 mm: more than two thirds of the triangles go
    /// (14,160 → 3,798); every vertex left is one of the sphere's (so on it); no face is folded over (its normal
    /// points outwards); and each face's centroid lies within the tolerance of the sphere. That
    /// is not a theorem of the quadric bound (which bounds the vertices against the merged faces'
    /// planes), but what it gives: 0.46 mm at 1 mm on this 120-segment sphere.
    #[test]
    fn a_dense_sphere_keeps_its_shape() {
        let r = 0.1f32;
        let dense = sphere(r, 120);
        let out = decimate(&dense, 1e-3);
        let (before, after) = (dense.indices.len() / 3, out.indices.len() / 3);
        let mut worst = 0.0f64;
        for t in out.indices.chunks_exact(3) {
            let p = [t[0], t[1], t[2]].map(|i| out.vertices[i as usize].position.map(f64::from));
            let c: [f64; 3] = std::array::from_fn(|k| (p[0][k] + p[1][k] + p[2][k]) / 3.0);
            worst = worst.max(r as f64 - dot(c, c).sqrt());
            assert!(dot(face_normal(p), c) > 0.0, "a face turned inwards");
        }
        eprintln!("{before} -> {after} triangles, centroids within {worst:.6} m of the sphere");
        assert!(after * 3 < before, "{before} -> {after}");
        assert!(worst <= 1e-3, "a centroid {worst} m inside the sphere");
        for v in &out.vertices {
            let d = dot(v.position.map(f64::from), v.position.map(f64::from)).sqrt();
            assert!((d - r as f64).abs() < 1e-6);
        }
        assert_eq!(decimate(&dense, 1e-3), out, "the same mesh twice");
    }

    /// The same sphere flat-shaded (three vertices per triangle, the triangle's normal, as an STL
    /// loads) is welded, simplified as much, and flat-shaded again: every face's vertices carry
    /// that face's own normal, which points outwards.
    #[test]
    fn a_flat_shaded_sphere_is_simplified_too() {
        let smooth = sphere(0.1, 120);
        let mut flat = TriMesh::default();
        for t in smooth.indices.chunks_exact(3) {
            let p = [t[0], t[1], t[2]].map(|i| smooth.vertices[i as usize].position);
            let n = face_normal(p.map(|q| q.map(f64::from)));
            let l = dot(n, n).sqrt();
            for q in p {
                flat.indices.push(flat.vertices.len() as u32);
                flat.vertices.push(Vertex {
                    position: q,
                    normal: n.map(|c| (c / l) as f32),
                });
            }
        }
        let out = decimate(&flat, 1e-3);
        let (before, after) = (flat.indices.len() / 3, out.indices.len() / 3);
        eprintln!("flat: {before} -> {after} triangles");
        assert!(after * 3 < before, "{before} -> {after}");
        assert_eq!(out.vertices.len(), out.indices.len());
        for t in out.indices.chunks_exact(3) {
            let v = [t[0], t[1], t[2]].map(|i| out.vertices[i as usize]);
            assert!(v[0].normal == v[1].normal && v[1].normal == v[2].normal);
            let c: [f64; 3] = std::array::from_fn(|k| v.iter().map(|x| x.position[k] as f64).sum());
            assert!(
                dot(v[0].normal.map(f64::from), c) > 0.0,
                "a face turned inwards"
            );
        }
    }

    /// What is not simplified comes back as it was: a coarse sphere at a tolerance below its
    /// faces' flatness, a cube (its faces are flat, so nothing inside them can go, and its
    /// corners and edges are held by its quadrics), and any tolerance that is not positive and
    /// finite.
    #[test]
    fn what_cannot_move_comes_back_as_it_was() {
        let coarse = sphere(0.1, 16);
        assert!(decimate(&coarse, 1e-5) == coarse);
        for t in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(decimate(&coarse, t) == coarse, "changed at {t}");
        }
        let cube = crate::geometry::box_mesh([0.2, 0.2, 0.2]);
        assert!(decimate(&cube, 1.0) == cube);
    }

    /// A vertex that is not finite neither moves nor draws others onto it: the rest simplifies.
    #[test]
    fn a_vertex_that_is_not_finite_stays() {
        let mut dense = sphere(0.1, 60);
        dense.vertices[100].position = [f32::NAN, 0.0, 0.0];
        let out = decimate(&dense, 1e-3);
        assert!(out.indices.len() < dense.indices.len());
        assert!(out.vertices.iter().any(|v| v.position[0].is_nan()));
    }
}

/// The largest factor by which a drawable's transform stretches a length: the largest singular
/// value of its 3×3 part (1 where that is not a positive number).
fn stretch_of(m: &nalgebra::Matrix4<f64>) -> f64 {
    let s = m
        .fixed_view::<3, 3>(0, 0)
        .into_owned()
        .singular_values()
        .max();
    if s.is_finite() && s > 0.0 {
        s
    } else {
        1.0
    }
}

/// The tolerance \[m, in the world\] to which meshes may be simplified for frames drawn from
/// `camera` under `options`: `detail_px` pixels at the distance where the stage's bounding sphere
/// comes nearest the eye, rounded down to a power of two so that a camera moving a little keeps
/// the meshes it has. 0 (draw as loaded) with `detail_px` 0 or the eye inside the sphere.
pub(crate) fn tolerance_for(
    options: &crate::RenderOptions,
    stage: &crate::Stage,
    camera: &crate::Camera,
) -> f64 {
    let centre = nalgebra::Point3::from(stage.centre);
    let nearest = (camera.eye - centre).norm() - stage.radius;
    if !(options.detail_px > 0.0 && nearest > 0.0) {
        return 0.0;
    }
    let pixel = 2.0 * nearest * (camera.fov_y / 2.0).tan() / options.height as f64;
    let tolerance = options.detail_px * pixel;
    if tolerance.is_finite() && tolerance > 0.0 {
        2f64.powi(tolerance.log2().floor() as i32)
    } else {
        0.0
    }
}

/// A renderer's meshes as loaded, which of them came from files, how much each drawable
/// stretches its mesh, and the tolerance the drawn meshes were simplified to.
#[derive(Debug)]
pub(crate) struct Detail {
    loaded: Vec<TriMesh>,
    from_file: Vec<bool>,
    /// Per mesh, the largest stretch of the drawables that use it (1 when none does).
    stretch: Vec<f64>,
    /// The world tolerance of the meshes drawn now (0: as loaded).
    tolerance: f64,
    /// The scene's simplified meshes, shared by its renderers: (mesh, tolerance's bits) → mesh.
    cache: crate::scene::SimplifiedMeshes,
}

impl Detail {
    pub(crate) fn new(scene: &crate::RobotScene) -> Detail {
        let mut stretch = vec![0.0f64; scene.meshes.len()];
        for d in &scene.drawables {
            stretch[d.mesh] = stretch[d.mesh].max(stretch_of(&d.link_from_mesh));
        }
        let from_file: Vec<bool> = (0..scene.meshes.len())
            .map(|m| scene.is_from_file(m))
            .collect();
        Detail {
            // Only a scene with a mesh file needs its meshes again; one of primitives alone never
            // changes them.
            loaded: if from_file.contains(&true) {
                scene.meshes.clone()
            } else {
                Vec::new()
            },
            from_file,
            stretch: stretch
                .into_iter()
                .map(|s| if s > 0.0 { s } else { 1.0 })
                .collect(),
            tolerance: 0.0,
            cache: scene.simplified(),
        }
    }

    /// The meshes to draw at world tolerance `tolerance`, or `None` when they are the ones drawn
    /// now (always, for a scene of primitives alone): each mesh read from a file simplified to
    /// `tolerance` over its drawables' largest stretch, each primitive as tessellated.
    pub(crate) fn refit(&mut self, tolerance: f64) -> Option<Vec<TriMesh>> {
        if self.loaded.is_empty() || tolerance == self.tolerance {
            return None;
        }
        self.tolerance = tolerance;
        let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        Some(
            self.loaded
                .iter()
                .enumerate()
                .map(|(i, m)| {
                    if !self.from_file[i] || tolerance <= 0.0 {
                        return m.clone();
                    }
                    cache
                        .entry((i, tolerance.to_bits()))
                        .or_insert_with(|| decimate(m, tolerance / self.stretch[i]))
                        .clone()
                })
                .collect(),
        )
    }
}
