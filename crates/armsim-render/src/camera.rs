//! The camera: an orbit (azimuth, elevation, distance around a target) or a look-at (eye and
//! target), each with a vertical field of view; whatever is left out frames the whole robot.
//! World frame z up (URDF's convention).

use nalgebra::{Matrix4, Point3, Vector3};

use crate::error::RenderError;

/// What the user asked of the camera; `None` fields take the framing default.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CameraSpec {
    /// Azimuth of the eye around the target, from +x towards +y \[deg\]. Default 45.
    pub azimuth_deg: Option<f64>,
    /// Elevation of the eye above the target's horizontal plane \[deg\], in \[−90, 90\]. Default 25.
    pub elevation_deg: Option<f64>,
    /// Eye to target \[m\]. Default: the whole robot fits the view with a 10% margin.
    pub distance: Option<f64>,
    /// The point looked at \[m\]. Default: the centre of the robot's bounds.
    pub target: Option<[f64; 3]>,
    /// The eye \[m\]; when given, the camera is a look-at from here to the target and azimuth,
    /// elevation and distance must be left out.
    pub eye: Option<[f64; 3]>,
    /// Vertical field of view \[deg\], in (0, 170). Default 40.
    pub fov_deg: Option<f64>,
}

/// Default azimuth \[deg\].
pub const DEFAULT_AZIMUTH_DEG: f64 = 45.0;
/// Default elevation \[deg\].
pub const DEFAULT_ELEVATION_DEG: f64 = 25.0;
/// Default vertical field of view \[deg\].
pub const DEFAULT_FOV_DEG: f64 = 40.0;

/// A resolved camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye \[m\].
    pub eye: Point3<f64>,
    /// Target \[m\].
    pub target: Point3<f64>,
    /// Up direction (unit, orthogonal to the view direction).
    pub up: Vector3<f64>,
    /// Vertical field of view \[rad\].
    pub fov_y: f64,
}

/// The largest |azimuth| accepted \[deg\]: ten turns either way (any angle is one of these).
pub const AZIMUTH_LIMIT_DEG: f64 = 3600.0;
/// The field of view accepted \[deg\]: a telephoto of 0.1° to a fisheye short of 170°.
pub const FOV_RANGE_DEG: (f64, f64) = (0.1, 170.0);
/// The eye-to-target distance accepted \[m\]: 1 mm to 100 km.
pub const DISTANCE_RANGE: (f64, f64) = (1e-3, 1e5);
/// The largest |coordinate| of an eye or a target \[m\]: 100 km from the robot's base.
pub const COORDINATE_LIMIT: f64 = 1e5;

fn within3(v: &[f64; 3]) -> bool {
    v.iter()
        .all(|x| x.is_finite() && x.abs() <= COORDINATE_LIMIT)
}

impl CameraSpec {
    /// Checks ranges before any work; errors name the option (`--fov`, ...).
    pub fn validate(&self) -> Result<(), RenderError> {
        if let Some(f) = self.fov_deg {
            let (lo, hi) = FOV_RANGE_DEG;
            if !(f.is_finite() && f >= lo && f < hi) {
                return Err(RenderError::invalid(
                    "--fov",
                    format!(
                        "{f}: expected a vertical field of view in degrees, {lo} <= fov < {hi}"
                    ),
                ));
            }
        }
        if let Some(a) = self.azimuth_deg {
            if !(a.is_finite() && a.abs() <= AZIMUTH_LIMIT_DEG) {
                return Err(RenderError::invalid(
                    "--azimuth",
                    format!("{a}: expected degrees in [-{AZIMUTH_LIMIT_DEG}, {AZIMUTH_LIMIT_DEG}]"),
                ));
            }
        }
        if let Some(e) = self.elevation_deg {
            if !(e.is_finite() && (-90.0..=90.0).contains(&e)) {
                return Err(RenderError::invalid(
                    "--elevation",
                    format!("{e}: expected degrees in [-90, 90]"),
                ));
            }
        }
        if let Some(d) = self.distance {
            let (lo, hi) = DISTANCE_RANGE;
            if !(d.is_finite() && (lo..=hi).contains(&d)) {
                return Err(RenderError::invalid(
                    "--distance",
                    format!("{d}: expected a distance in metres in [{lo}, {hi}]"),
                ));
            }
        }
        if let Some(t) = &self.target {
            if !within3(t) {
                return Err(RenderError::invalid(
                    "--target",
                    format!("expected X,Y,Z in metres, each within ±{COORDINATE_LIMIT}"),
                ));
            }
        }
        if let Some(e) = &self.eye {
            if !within3(e) {
                return Err(RenderError::invalid(
                    "--eye",
                    format!("expected X,Y,Z in metres, each within ±{COORDINATE_LIMIT}"),
                ));
            }
            if self.azimuth_deg.is_some() || self.elevation_deg.is_some() || self.distance.is_some()
            {
                return Err(RenderError::invalid(
                    "--eye",
                    "a look-at camera (--eye) takes no --azimuth, --elevation or --distance",
                ));
            }
            if let Some(t) = &self.target {
                let d = Vector3::from(*e) - Vector3::from(*t);
                if d.norm() < DISTANCE_RANGE.0 {
                    return Err(RenderError::invalid(
                        "--eye",
                        format!(
                            "the eye is {:.3e} m from the target; expected at least {} m",
                            d.norm(),
                            DISTANCE_RANGE.0
                        ),
                    ));
                }
            }
        }
        Ok(())
    }

    /// The camera for a scene bounded by the sphere (`centre`, `radius`) seen at `aspect`
    /// (width / height). Validate first.
    pub fn resolve(&self, centre: [f64; 3], radius: f64, aspect: f64) -> Camera {
        let fov_y = self.fov_deg.unwrap_or(DEFAULT_FOV_DEG).to_radians();
        let target = Point3::from(self.target.unwrap_or(centre));
        let radius = radius.max(1e-3);
        // The narrower of the two half-angles must hold the sphere, plus 10%.
        let half_x = ((fov_y * 0.5).tan() * aspect).atan();
        let half = (fov_y * 0.5).min(half_x);
        let fit = 1.1 * radius / half.sin();
        if let Some(eye) = self.eye {
            let eye = Point3::from(eye);
            let fwd = (target - eye).normalize();
            let mut up = Vector3::z();
            if fwd.cross(&up).norm() < 1e-6 {
                up = Vector3::y();
            }
            let right = fwd.cross(&up).normalize();
            return Camera {
                eye,
                target,
                up: right.cross(&fwd),
                fov_y,
            };
        }
        let az = self.azimuth_deg.unwrap_or(DEFAULT_AZIMUTH_DEG).to_radians();
        let el = self
            .elevation_deg
            .unwrap_or(DEFAULT_ELEVATION_DEG)
            .to_radians();
        let dist = self.distance.unwrap_or(fit);
        let dir = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
        // The derivative of `dir` by elevation: orthogonal to it and never degenerate (at the
        // poles it points away from the azimuth).
        let up = Vector3::new(-el.sin() * az.cos(), -el.sin() * az.sin(), el.cos());
        Camera {
            eye: target + dir * dist,
            target,
            up,
            fov_y,
        }
    }
}

impl CameraSpec {
    /// As [`CameraSpec::resolve`] for the box `lo`..`hi`, but with the default distance fitted to
    /// the box's eight corners (10% margin on the tighter side) instead of its bounding sphere:
    /// the robot fills the frame.
    pub fn resolve_box(&self, lo: [f64; 3], hi: [f64; 3], aspect: f64) -> Camera {
        let lo_v = Vector3::from(lo);
        let hi_v = Vector3::from(hi);
        let centre = (lo_v + hi_v) * 0.5;
        let radius = ((hi_v - lo_v) * 0.5).norm();
        let mut cam = self.resolve([centre.x, centre.y, centre.z], radius, aspect);
        if self.distance.is_some() || self.eye.is_some() {
            return cam;
        }
        let dir = (cam.eye - cam.target).normalize();
        let right = cam.up.cross(&dir);
        let tan_y = (cam.fov_y * 0.5).tan() * 0.9;
        let tan_x = tan_y * aspect;
        let mut d: f64 = 1e-3;
        for k in 0..8 {
            let c = Vector3::new(
                if k & 1 == 0 { lo[0] } else { hi[0] },
                if k & 2 == 0 { lo[1] } else { hi[1] },
                if k & 4 == 0 { lo[2] } else { hi[2] },
            );
            let p = c - cam.target.coords;
            let along = p.dot(&dir);
            d = d
                .max(along + p.dot(&right).abs() / tan_x)
                .max(along + p.dot(&cam.up).abs() / tan_y);
        }
        cam.eye = cam.target + dir * d;
        cam
    }
}

impl Camera {
    /// World to view (right-handed, looking down −z).
    pub fn view(&self) -> Matrix4<f64> {
        Matrix4::look_at_rh(&self.eye, &self.target, &self.up)
    }

    /// View to clip for wgpu (depth in \[0, 1\]).
    pub fn projection(&self, aspect: f64, near: f64, far: f64) -> Matrix4<f64> {
        let f = 1.0 / (self.fov_y * 0.5).tan();
        Matrix4::new(
            f / aspect,
            0.0,
            0.0,
            0.0,
            0.0,
            f,
            0.0,
            0.0,
            0.0,
            0.0,
            far / (near - far),
            near * far / (near - far),
            0.0,
            0.0,
            -1.0,
            0.0,
        )
    }
}

/// Orthographic projection for wgpu (depth in \[0, 1\]) of the box l..r, b..t, −near..−far.
pub fn orthographic(l: f64, r: f64, b: f64, t: f64, near: f64, far: f64) -> Matrix4<f64> {
    Matrix4::new(
        2.0 / (r - l),
        0.0,
        0.0,
        -(r + l) / (r - l),
        0.0,
        2.0 / (t - b),
        0.0,
        -(t + b) / (t - b),
        0.0,
        0.0,
        1.0 / (near - far),
        near / (near - far),
        0.0,
        0.0,
        0.0,
        1.0,
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn project(m: &Matrix4<f64>, p: [f64; 3]) -> [f64; 3] {
        let v = m * nalgebra::Vector4::new(p[0], p[1], p[2], 1.0);
        [v.x / v.w, v.y / v.w, v.z / v.w]
    }

    #[test]
    fn default_framing_holds_the_bounding_sphere() {
        // Every point of the sphere's silhouette must land inside the unit NDC square.
        for aspect in [0.5, 1.0, 16.0 / 9.0] {
            let cam = CameraSpec::default().resolve([0.1, -0.2, 0.4], 0.7, aspect);
            let vp = cam.projection(aspect, 0.01, 100.0) * cam.view();
            let c = Vector3::new(0.1, -0.2, 0.4);
            let mut worst: f64 = 0.0;
            for i in 0..64 {
                let a = std::f64::consts::TAU * i as f64 / 64.0;
                for j in 0..32 {
                    let b = std::f64::consts::PI * j as f64 / 31.0;
                    let p = c + 0.7 * Vector3::new(b.sin() * a.cos(), b.sin() * a.sin(), b.cos());
                    let n = project(&vp, [p.x, p.y, p.z]);
                    worst = worst.max(n[0].abs()).max(n[1].abs());
                    assert!(n[2] > 0.0 && n[2] < 1.0);
                }
            }
            // Fits (< 1), and not absurdly small (> 0.8: the 10% margin and the sphere's
            // perspective silhouette being a little smaller than its radius suggests).
            assert!(worst < 1.0 && worst > 0.8, "aspect {aspect}: {worst}");
        }
    }

    #[test]
    fn box_framing_is_tight_and_holds_every_corner() {
        let (lo, hi) = ([-0.3, -0.1, 0.0], [0.4, 0.2, 0.9]);
        for aspect in [0.6, 1.0, 16.0 / 9.0] {
            for az in [0.0, 45.0, 200.0] {
                let spec = CameraSpec {
                    azimuth_deg: Some(az),
                    ..Default::default()
                };
                let cam = spec.resolve_box(lo, hi, aspect);
                let vp = cam.projection(aspect, 0.01, 100.0) * cam.view();
                let mut worst: f64 = 0.0;
                for k in 0..8 {
                    let c = [
                        if k & 1 == 0 { lo[0] } else { hi[0] },
                        if k & 2 == 0 { lo[1] } else { hi[1] },
                        if k & 4 == 0 { lo[2] } else { hi[2] },
                    ];
                    let n = project(&vp, c);
                    worst = worst.max(n[0].abs()).max(n[1].abs());
                }
                // Inside the 10% margin, and touching it on the tighter side.
                assert!(
                    worst <= 0.9 + 1e-9 && worst > 0.89,
                    "aspect {aspect}, az {az}: {worst}"
                );
            }
        }
    }

    #[test]
    fn orbit_and_look_at_agree_and_straight_down_is_not_degenerate() {
        let spec = CameraSpec {
            azimuth_deg: Some(30.0),
            elevation_deg: Some(90.0),
            distance: Some(2.0),
            target: Some([0.0, 0.0, 0.0]),
            ..Default::default()
        };
        let cam = spec.resolve([0.0; 3], 1.0, 1.0);
        assert!((cam.eye - Point3::new(0.0, 0.0, 2.0)).norm() < 1e-12);
        assert!(cam.view().iter().all(|x| x.is_finite()));
        let look = CameraSpec {
            eye: Some([1.0, 1.0, 1.0]),
            target: Some([0.0, 0.0, 0.0]),
            ..Default::default()
        }
        .resolve([0.0; 3], 1.0, 1.0);
        let orbit = CameraSpec {
            azimuth_deg: Some(45.0),
            elevation_deg: Some(35.264389682754654),
            distance: Some(3f64.sqrt()),
            target: Some([0.0; 3]),
            ..Default::default()
        }
        .resolve([0.0; 3], 1.0, 1.0);
        assert!((look.view() - orbit.view()).norm() < 1e-9);
        let down = CameraSpec {
            eye: Some([0.0, 0.0, 3.0]),
            target: Some([0.0, 0.0, 0.0]),
            ..Default::default()
        }
        .resolve([0.0; 3], 1.0, 1.0);
        assert!(down.view().iter().all(|x| x.is_finite()));
    }

    #[test]
    fn bad_cameras_are_refused_by_name() {
        let cases = [
            (
                CameraSpec {
                    fov_deg: Some(0.0),
                    ..Default::default()
                },
                "--fov",
            ),
            (
                CameraSpec {
                    fov_deg: Some(f64::NAN),
                    ..Default::default()
                },
                "--fov",
            ),
            (
                CameraSpec {
                    elevation_deg: Some(95.0),
                    ..Default::default()
                },
                "--elevation",
            ),
            (
                CameraSpec {
                    distance: Some(-1.0),
                    ..Default::default()
                },
                "--distance",
            ),
            (
                CameraSpec {
                    eye: Some([0.0; 3]),
                    target: Some([0.0; 3]),
                    ..Default::default()
                },
                "--eye",
            ),
            (
                CameraSpec {
                    eye: Some([1.0; 3]),
                    azimuth_deg: Some(3.0),
                    ..Default::default()
                },
                "--eye",
            ),
        ];
        for (spec, field) in cases {
            let e = spec.validate().unwrap_err().to_string();
            assert!(e.starts_with(field), "{e}");
        }
        assert!(CameraSpec::default().validate().is_ok());
    }
}
