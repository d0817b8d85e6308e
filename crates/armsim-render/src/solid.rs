//! Whether a mesh is the surface of a solid seen from outside, so that its back faces need not be
//! drawn (back-face culling).
//!
//! A mesh passes when, with its vertices welded by position (bit for bit, −0 as +0):
//! - every edge of a triangle that has an area is shared by exactly one other triangle, which runs
//!   along it the other way: the surface is closed, two-sided nowhere, and consistently wound;
//! - each connected piece of it encloses a positive volume: its triangles are counter-clockwise
//!   seen from outside, as [`crate::geometry::TriMesh`] has them.
//!
//! From an eye outside such a surface, the first face a ray meets is a front face, so a back face
//! is hidden wherever it would be drawn: culling it changes no pixel but where rasterisation breaks
//! a tie between the two. A mesh that fails (an open shell, a single-sided plane, an inside-out or
//! non-manifold mesh) is drawn with both sides, as before. What the test does not see: a surface
//! that passes through itself, whose back faces can show through the intersection.

use std::collections::HashMap;

use crate::geometry::TriMesh;

/// Whether `mesh` bounds solids seen from outside (see the module docs). An empty mesh does not.
pub(crate) fn bounds_solid(mesh: &TriMesh) -> bool {
    let n = mesh.vertices.len();
    // Welded vertex ids, in the order positions first appear.
    let mut ids: HashMap<[u32; 3], u32> = HashMap::with_capacity(n);
    let mut weld = Vec::with_capacity(n);
    for v in &mesh.vertices {
        let key = v.position.map(|x| (x + 0.0).to_bits());
        let next = ids.len() as u32;
        weld.push(*ids.entry(key).or_insert(next));
    }
    let mut edges: Vec<u64> = Vec::with_capacity(mesh.indices.len());
    let mut pieces = Pieces::new(ids.len());
    let mut triangles = Vec::with_capacity(mesh.indices.len() / 3);
    for t in mesh.indices.chunks_exact(3) {
        let Some(w) = t
            .iter()
            .map(|&i| weld.get(i as usize).copied())
            .collect::<Option<Vec<u32>>>()
        else {
            return false;
        };
        if w[0] == w[1] || w[1] == w[2] || w[2] == w[0] {
            continue; // no area: it covers no pixel and bounds nothing
        }
        for k in 0..3 {
            edges.push(edge_key(w[k], w[(k + 1) % 3]));
        }
        pieces.join(w[0], w[1]);
        pieces.join(w[0], w[2]);
        triangles.push((t, w[0]));
    }
    if triangles.is_empty() {
        return false;
    }
    edges.sort_unstable();
    let closed = edges.windows(2).all(|p| p[0] != p[1])
        && edges.iter().all(|&e| {
            edges
                .binary_search(&edge_key((e & 0xffff_ffff) as u32, (e >> 32) as u32))
                .is_ok()
        });
    if !closed {
        return false;
    }
    // Six times each piece's signed volume: the sum of p0 · (p1 × p2) over its triangles.
    let mut volume: HashMap<u32, f64> = HashMap::new();
    for (t, w0) in triangles {
        let p = |k: usize| {
            let [x, y, z] = mesh.vertices[t[k] as usize].position;
            nalgebra::Vector3::new(x as f64, y as f64, z as f64)
        };
        *volume.entry(pieces.root(w0)).or_insert(0.0) += p(0).dot(&p(1).cross(&p(2)));
    }
    volume.values().all(|&v| v > 0.0)
}

fn edge_key(from: u32, to: u32) -> u64 {
    (from as u64) << 32 | to as u64
}

/// Connected pieces by union-find over welded vertex ids.
struct Pieces(Vec<u32>);

impl Pieces {
    fn new(n: usize) -> Pieces {
        Pieces((0..n as u32).collect())
    }

    fn root(&mut self, mut a: u32) -> u32 {
        while self.0[a as usize] != a {
            let up = self.0[self.0[a as usize] as usize];
            self.0[a as usize] = up;
            a = up;
        }
        a
    }

    fn join(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.root(a), self.root(b));
        if ra != rb {
            self.0[ra.max(rb) as usize] = ra.min(rb);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{box_mesh, Vertex};

    fn flipped(mut m: TriMesh) -> TriMesh {
        for t in m.indices.chunks_exact_mut(3) {
            t.swap(1, 2);
        }
        m
    }

    fn shifted(m: &TriMesh, by: f32) -> TriMesh {
        let mut m = m.clone();
        for v in &mut m.vertices {
            v.position[0] += by;
        }
        m
    }

    fn joined(a: &TriMesh, b: &TriMesh) -> TriMesh {
        let mut m = a.clone();
        let base = m.vertices.len() as u32;
        m.vertices.extend_from_slice(&b.vertices);
        m.indices.extend(b.indices.iter().map(|i| i + base));
        m
    }

    #[test]
    fn a_box_bounds_a_solid_and_its_faces_turned_inside_do_not() {
        let b = box_mesh([0.1, 0.2, 0.3]);
        assert!(bounds_solid(&b), "a box's six quads share their corners");
        assert!(!bounds_solid(&flipped(b.clone())), "inside out");
        assert!(!bounds_solid(&TriMesh::default()), "empty");
    }

    #[test]
    fn an_open_or_doubled_surface_is_not_a_solid() {
        let b = box_mesh([1.0, 1.0, 1.0]);
        let mut open = b.clone();
        open.indices.truncate(open.indices.len() - 6); // the -z face gone
        assert!(!bounds_solid(&open));
        // The same face twice: its edges run three times each way.
        let mut doubled = b.clone();
        doubled.indices.extend_from_slice(&b.indices[..6]);
        assert!(!bounds_solid(&doubled));
        // One triangle seen from both sides (a two-sided sheet) is closed but encloses nothing.
        let sheet = TriMesh {
            vertices: [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
                .map(|position| Vertex {
                    position,
                    normal: [0.0, 0.0, 1.0],
                })
                .to_vec(),
            indices: vec![0, 1, 2, 0, 2, 1],
        };
        assert!(!bounds_solid(&sheet));
    }

    #[test]
    fn every_piece_must_face_out() {
        let b = box_mesh([1.0, 1.0, 1.0]);
        let far = shifted(&b, 5.0);
        assert!(bounds_solid(&joined(&b, &far)), "two boxes apart");
        // A big box outside out and a small one inside out, apart: the total volume is positive,
        // but the small one would be culled from the side it shows.
        let small_inverted = flipped(shifted(&box_mesh([0.5, 0.5, 0.5]), 5.0));
        assert!(!bounds_solid(&joined(&b, &small_inverted)));
    }

    #[test]
    fn degenerate_triangles_and_bad_indices() {
        let mut b = box_mesh([1.0, 1.0, 1.0]);
        b.indices.extend_from_slice(&[0, 0, 1]); // no area: ignored
        assert!(bounds_solid(&b));
        b.indices.extend_from_slice(&[0, 1, 999]); // out of range
        assert!(!bounds_solid(&b));
        let mut nan = box_mesh([1.0, 1.0, 1.0]);
        for v in &mut nan.vertices {
            v.position[0] = f32::NAN;
        }
        assert!(
            !bounds_solid(&nan),
            "a volume that is not a number is not positive"
        );
    }
}
