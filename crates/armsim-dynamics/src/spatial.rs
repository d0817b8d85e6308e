//! Spatial algebra in body coordinates (Featherstone): motion `(ω, v)`, force `(n, f)`, rigid
//! transforms and spatial inertia, all on 3-vectors (no 6×6 matrices in the hot loops).

use nalgebra::{Matrix3, Vector3};

/// A spatial motion vector: angular velocity `w` and the linear velocity `v` of the frame origin.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Motion {
    /// Angular part \[rad/s\].
    pub w: Vector3<f64>,
    /// Linear part \[m/s\].
    pub v: Vector3<f64>,
}

/// A spatial force: moment `n` about the frame origin and force `f`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Force {
    /// Moment \[N·m\].
    pub n: Vector3<f64>,
    /// Force \[N\].
    pub f: Vector3<f64>,
}

impl Motion {
    /// Zero.
    pub fn zero() -> Self {
        Motion::default()
    }

    /// `self ×m m` (motion cross product).
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            w: self.w.cross(&m.w),
            v: self.w.cross(&m.v) + self.v.cross(&m.w),
        }
    }

    /// `self ×f f` (force cross product).
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            n: self.w.cross(&f.n) + self.v.cross(&f.f),
            f: self.w.cross(&f.f),
        }
    }

    /// Power `self · f`.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.w.dot(&f.n) + self.v.dot(&f.f)
    }
}

impl std::ops::Add for Motion {
    type Output = Motion;
    fn add(self, o: Motion) -> Motion {
        Motion {
            w: self.w + o.w,
            v: self.v + o.v,
        }
    }
}

impl std::ops::Mul<f64> for Motion {
    type Output = Motion;
    fn mul(self, s: f64) -> Motion {
        Motion {
            w: self.w * s,
            v: self.v * s,
        }
    }
}

impl std::ops::Add for Force {
    type Output = Force;
    fn add(self, o: Force) -> Force {
        Force {
            n: self.n + o.n,
            f: self.f + o.f,
        }
    }
}

impl std::ops::AddAssign for Force {
    fn add_assign(&mut self, o: Force) {
        self.n += o.n;
        self.f += o.f;
    }
}

/// The pose of a child frame in its parent: rotation `rot` (parent_from_child) and the child
/// origin `pos` in parent coordinates.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// parent_R_child.
    pub rot: Matrix3<f64>,
    /// Child origin in the parent frame \[m\].
    pub pos: Vector3<f64>,
}

impl Transform {
    /// Identity.
    pub fn identity() -> Self {
        Transform {
            rot: Matrix3::identity(),
            pos: Vector3::zeros(),
        }
    }

    /// `self ∘ other` (other expressed in self's child frame).
    #[inline]
    pub fn compose(&self, other: &Transform) -> Transform {
        Transform {
            rot: self.rot * other.rot,
            pos: self.pos + self.rot * other.pos,
        }
    }

    /// A parent-frame motion expressed in the child frame.
    #[inline]
    pub fn motion_to_child(&self, m: &Motion) -> Motion {
        let rt = self.rot.transpose();
        Motion {
            w: rt * m.w,
            v: rt * (m.v + m.w.cross(&self.pos)),
        }
    }

    /// A child-frame force expressed in the parent frame.
    #[inline]
    pub fn force_to_parent(&self, f: &Force) -> Force {
        let fp = self.rot * f.f;
        Force {
            n: self.rot * f.n + self.pos.cross(&fp),
            f: fp,
        }
    }
}

/// Spatial inertia about the frame origin: mass `m`, first moment `h = m·c`, rotational inertia
/// `io` about the origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertia {
    /// Mass \[kg\].
    pub m: f64,
    /// First moment m·c \[kg·m\].
    pub h: Vector3<f64>,
    /// Rotational inertia about the origin \[kg·m²\].
    pub io: Matrix3<f64>,
}

fn skew_square(x: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::identity() * x.dot(x) - x * x.transpose()
}

impl Inertia {
    /// From mass, centre of mass and inertia about the centre of mass.
    pub fn from_com(m: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        Inertia {
            m,
            h: com * m,
            io: inertia_com + skew_square(&com) * m,
        }
    }

    /// Zero.
    pub fn zero() -> Self {
        Inertia {
            m: 0.0,
            h: Vector3::zeros(),
            io: Matrix3::zeros(),
        }
    }

    /// `I · motion`.
    #[inline]
    pub fn mul_motion(&self, m: &Motion) -> Force {
        Force {
            n: self.io * m.w + self.h.cross(&m.v),
            f: m.v * self.m + m.w.cross(&self.h),
        }
    }

    /// This child-frame inertia expressed in the parent frame of `x`.
    pub fn to_parent(&self, x: &Transform) -> Inertia {
        // io_p = R io Rᵀ + m [S(c + p) − S(c)] with m c = R h, S(x) = (x·x) 1 − x xᵀ:
        // m [S(c + p) − S(c)] = (2 h·p + m p·p) 1 − (h pᵀ + p hᵀ + m p pᵀ). Only the upper
        // triangle is computed; the result is symmetric.
        let r = &x.rot;
        let p = &x.pos;
        let h = r * self.h;
        let a = r * self.io;
        let diag = 2.0 * h.dot(p) + self.m * p.dot(p);
        let mut io = Matrix3::zeros();
        for row in 0..3 {
            for col in row..3 {
                let rot = a[(row, 0)] * r[(col, 0)]
                    + a[(row, 1)] * r[(col, 1)]
                    + a[(row, 2)] * r[(col, 2)];
                let shift = -(h[row] * p[col] + p[row] * h[col] + self.m * p[row] * p[col]);
                let v = rot + shift + if row == col { diag } else { 0.0 };
                io[(row, col)] = v;
                io[(col, row)] = v;
            }
        }
        Inertia {
            m: self.m,
            h: h + p * self.m,
            io,
        }
    }
}

impl std::ops::AddAssign for Inertia {
    fn add_assign(&mut self, o: Inertia) {
        self.m += o.m;
        self.h += o.h;
        self.io += o.io;
    }
}
