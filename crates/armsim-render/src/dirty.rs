//! The part of a frame that a change of pose can reach. A renderer whose camera, light and look
//! are those of its last drawn frame redraws only that part and keeps the rest of the frame.
//!
//! A drawable that moved changes pixels only inside the screen projection of its mesh's box at
//! its old pose and at its new one (perspective maps a convex box to the convex hull of its
//! projected corners), and, where it casts a shadow, inside the projection of the volume its
//! shadow sweeps from the box down to the ground along the light (the convex hull of the box's
//! corners and their shadows on the ground): a shadow falls on the ground or on a part inside that
//! volume. The shadow's box is widened first by what blurs and shifts a shadow's edge: the
//! comparison sampler's 2×2 filter (a texel either side) and the shading's normal offset.
//! Nothing else in a frame depends on a drawable's pose: the ground's colour, the light and the
//! camera are fixed while the renderer's globals are.

use nalgebra::{Matrix4, Vector3, Vector4};

/// A mesh's box in its own frame: lowest and highest corner.
pub(crate) type MeshBox = ([f64; 3], [f64; 3]);

/// A rectangle of pixels: columns `x..x + width`, rows `y..y + height`, from the top-left.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Rect {
    pub x: u32,
    pub y: u32,
    pub width: u32,
    pub height: u32,
}

impl Rect {
    /// The whole `width`×`height` frame.
    pub fn full(width: u32, height: u32) -> Rect {
        Rect {
            x: 0,
            y: 0,
            width,
            height,
        }
    }

    /// Pixels it covers.
    pub fn area(self) -> u64 {
        self.width as u64 * self.height as u64
    }

    /// Grown by `by` pixels on every side, within a `width`×`height` frame.
    pub fn expanded(self, by: u32, width: u32, height: u32) -> Rect {
        let x0 = self.x.saturating_sub(by);
        let y0 = self.y.saturating_sub(by);
        let x1 = (self.x + self.width).saturating_add(by).min(width);
        let y1 = (self.y + self.height).saturating_add(by).min(height);
        Rect {
            x: x0,
            y: y0,
            width: x1.saturating_sub(x0),
            height: y1.saturating_sub(y0),
        }
    }
}

/// How a drawable's shadow reaches the ground.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ShadowSweep {
    /// Unit vector from the scene toward the (directional) light.
    pub toward_light: Vector3<f64>,
    /// Height of the ground \[m\].
    pub ground_z: f64,
    /// How far the shadow's edge may lie outside the caster's box \[m\].
    pub margin: f64,
}

/// Screen bounds of what the changed drawables can reach, in pixels.
pub(crate) struct ScreenBounds {
    view_proj: Matrix4<f64>,
    width: f64,
    height: f64,
    lo: [f64; 2],
    hi: [f64; 2],
    /// A point was at or behind the camera's plane: its projection is unbounded.
    unbounded: bool,
}

impl ScreenBounds {
    /// Empty bounds for a `width`×`height` frame seen through `view_proj`.
    pub fn new(view_proj: Matrix4<f64>, width: u32, height: u32) -> ScreenBounds {
        ScreenBounds {
            view_proj,
            width: width as f64,
            height: height as f64,
            lo: [f64::INFINITY; 2],
            hi: [f64::NEG_INFINITY; 2],
            unbounded: false,
        }
    }

    fn add(&mut self, p: &Vector3<f64>) {
        let c = self.view_proj * Vector4::new(p.x, p.y, p.z, 1.0);
        if c.w.partial_cmp(&1e-9) != Some(std::cmp::Ordering::Greater) {
            self.unbounded = true;
            return;
        }
        let x = (c.x / c.w + 1.0) / 2.0 * self.width;
        let y = (1.0 - c.y / c.w) / 2.0 * self.height;
        if !(x.is_finite() && y.is_finite()) {
            self.unbounded = true;
            return;
        }
        self.lo = [self.lo[0].min(x), self.lo[1].min(y)];
        self.hi = [self.hi[0].max(x), self.hi[1].max(y)];
    }

    /// Adds what the mesh box `(lo, hi)` posed by `world_from_mesh` can change: its own projection
    /// and, with `shadow`, that of its shadow's sweep to the ground.
    pub fn add_box(
        &mut self,
        world_from_mesh: &Matrix4<f64>,
        (lo, hi): MeshBox,
        shadow: Option<&ShadowSweep>,
    ) {
        let mut world_lo = Vector3::repeat(f64::INFINITY);
        let mut world_hi = Vector3::repeat(f64::NEG_INFINITY);
        for k in 0..8 {
            let c = Vector3::new(
                if k & 1 == 0 { lo[0] } else { hi[0] },
                if k & 2 == 0 { lo[1] } else { hi[1] },
                if k & 4 == 0 { lo[2] } else { hi[2] },
            );
            let w = world_from_mesh.transform_point(&c.into()).coords;
            world_lo = world_lo.inf(&w);
            world_hi = world_hi.sup(&w);
            self.add(&w);
        }
        let Some(s) = shadow else {
            return;
        };
        // Below about 3° of elevation a shadow reaches far across the ground: everything.
        if s.toward_light.z.partial_cmp(&0.05) != Some(std::cmp::Ordering::Greater) {
            self.unbounded = true;
            return;
        }
        let (a, b) = (
            world_lo.add_scalar(-s.margin),
            world_hi.add_scalar(s.margin),
        );
        for k in 0..8 {
            let c = Vector3::new(
                if k & 1 == 0 { a.x } else { b.x },
                if k & 2 == 0 { a.y } else { b.y },
                if k & 4 == 0 { a.z } else { b.z },
            );
            self.add(&c);
            if c.z > s.ground_z {
                self.add(&(c - s.toward_light * ((c.z - s.ground_z) / s.toward_light.z)));
            }
        }
    }

    /// The pixels whose centres lie within the bounds grown by `margin` pixels, within the frame;
    /// `None` when they are unbounded or empty (redraw everything).
    pub fn rect(&self, margin: u32) -> Option<Rect> {
        if self.unbounded || self.lo[0] > self.hi[0] || self.lo[1] > self.hi[1] {
            return None;
        }
        let m = margin as f64;
        let clamp = |v: f64, max: f64| v.clamp(0.0, max) as u32;
        let x0 = clamp((self.lo[0] - m).floor(), self.width);
        let y0 = clamp((self.lo[1] - m).floor(), self.height);
        let x1 = clamp((self.hi[0] + m).ceil(), self.width);
        let y1 = clamp((self.hi[1] + m).ceil(), self.height);
        (x1 > x0 && y1 > y0).then_some(Rect {
            x: x0,
            y: y0,
            width: x1 - x0,
            height: y1 - y0,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame() -> ScreenBounds {
        // A camera at z = 5 looking down -z, 90° field of view, 100×100 px: x ∈ [-5, 5] at z = 0
        // maps to 0..100 px.
        let eye = nalgebra::Point3::new(0.0, 0.0, 5.0);
        let view = Matrix4::look_at_rh(
            &eye,
            &nalgebra::Point3::origin(),
            &Vector3::y_axis().into_inner(),
        );
        let proj = Matrix4::new_perspective(1.0, std::f64::consts::FRAC_PI_2, 0.1, 100.0);
        ScreenBounds::new(proj * view, 100, 100)
    }

    #[test]
    fn a_box_covers_its_projection_and_its_shadow_reaches_the_ground() {
        let mut b = frame();
        // A unit cube centred at the origin: x ∈ [-0.5, 0.5] at depths 4.5..5.5 from the eye.
        let cube = ([-0.5; 3], [0.5; 3]);
        b.add_box(&Matrix4::identity(), cube, None);
        let r = b.rect(0).expect("in view");
        // The near face (z = 0.5, 4.5 from the eye) spans ±0.5/4.5·50 px around the centre.
        let half = 0.5f64 / 4.5 * 50.0;
        assert_eq!(r.x, (50.0 - half).floor() as u32);
        assert_eq!(r.x + r.width, (50.0 + half).ceil() as u32);
        // Light from +x, 45° up, ground at z = -2: the shadow reaches x = -0.5 - 2.5 - margin.
        let mut s = frame();
        let sweep = ShadowSweep {
            toward_light: Vector3::new(1.0, 0.0, 1.0).normalize(),
            ground_z: -2.0,
            margin: 0.0,
        };
        s.add_box(&Matrix4::identity(), cube, Some(&sweep));
        let rs = s.rect(0).expect("in view");
        // x = -3 at z = -2, 7 from the eye: 50 - 3/7·50 px.
        assert_eq!(rs.x, (50.0f64 - 3.0 / 7.0 * 50.0).floor() as u32);
        assert_eq!(rs.x + rs.width, r.x + r.width, "nothing on the lit side");
    }

    #[test]
    fn behind_the_camera_or_a_grazing_light_is_everything() {
        let mut b = frame();
        b.add_box(
            &Matrix4::new_translation(&Vector3::new(0.0, 0.0, 6.0)),
            ([-0.5; 3], [0.5; 3]),
            None,
        );
        assert_eq!(b.rect(2), None);
        let mut g = frame();
        let sweep = ShadowSweep {
            toward_light: Vector3::new(1.0, 0.0, 0.01).normalize(),
            ground_z: -2.0,
            margin: 0.0,
        };
        g.add_box(&Matrix4::identity(), ([-0.5; 3], [0.5; 3]), Some(&sweep));
        assert_eq!(g.rect(2), None);
        assert_eq!(frame().rect(2), None, "nothing added");
    }

    #[test]
    fn rects_grow_within_the_frame() {
        let r = Rect {
            x: 1,
            y: 90,
            width: 10,
            height: 8,
        };
        assert_eq!(
            r.expanded(3, 100, 100),
            Rect {
                x: 0,
                y: 87,
                width: 14,
                height: 13
            }
        );
        assert_eq!(Rect::full(100, 50).area(), 5000);
    }
}
