//! Cameras: look-at pose plus orthographic or perspective projection.

use crate::scene::Bounds;
use nalgebra::{Matrix4, Point3, Vector3};

/// Named view directions for a world with +z up (robot base frame Σ0).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum View {
    /// From −y looking along +y: x right, z up.
    Front,
    /// From +z looking down: x right, y up (the plane of a planar arm).
    Top,
    /// From +x looking along −x: y right, z up.
    Side,
    /// From direction (1, −1, 1) (isometric): x towards the lower right-front,
    /// y towards the upper right-back, z up.
    Iso,
}

impl View {
    /// (unit direction from the target towards the eye, image up direction), world frame.
    pub fn directions(self) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            View::Front => (-Vector3::y(), Vector3::z()),
            View::Top => (Vector3::z(), Vector3::y()),
            View::Side => (Vector3::x(), Vector3::z()),
            View::Iso => (Vector3::new(1.0, -1.0, 1.0).normalize(), Vector3::z()),
        }
    }
}

/// Projection of a [`Camera`].
#[derive(Clone, Copy, Debug)]
pub enum Projection {
    /// Parallel projection; `half_height` is the distance in metres from the
    /// image centre to its top edge (the horizontal half width follows from the
    /// image aspect ratio: `half_height * width / height`).
    Orthographic {
        /// Half of the visible height, m.
        half_height: f64,
    },
    /// Pinhole projection with vertical field of view `fovy_rad` (radians,
    /// full angle from bottom edge to top edge).
    Perspective {
        /// Vertical field of view, rad.
        fovy_rad: f64,
    },
}

/// A look-at camera in world coordinates (metres).
///
/// The view direction is `target - eye`; `up` picks the roll (it need not be
/// orthogonal to the view direction, only not parallel to it). Image x runs
/// along `view × up` (right), image y along the up direction.
#[derive(Clone, Copy, Debug)]
pub struct Camera {
    /// Camera position, m (for orthographic cameras it only sets the view
    /// direction; depth range is taken from the scene).
    pub eye: Point3<f64>,
    /// Point looked at; it appears at the image centre, m.
    pub target: Point3<f64>,
    /// Approximate up direction of the image, world frame.
    pub up: Vector3<f64>,
    /// Orthographic or perspective.
    pub projection: Projection,
}

/// Orthonormal camera basis: right, up, forward (unit vectors, world frame).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Basis {
    pub right: Vector3<f64>,
    pub up: Vector3<f64>,
    pub forward: Vector3<f64>,
}

impl Camera {
    /// Orthographic camera looking at the plane z = 0 from +z (x right, y up),
    /// centred on `center`, showing at least `half_height` metres above and
    /// below it (textbook view of a planar arm).
    pub fn planar_xy(center: Point3<f64>, half_height: f64) -> Camera {
        let dist = (10.0 * half_height.abs()).max(10.0);
        Camera {
            eye: center + Vector3::new(0.0, 0.0, dist),
            target: center,
            up: Vector3::y(),
            projection: Projection::Orthographic { half_height },
        }
    }

    /// Perspective camera at `eye` looking at `target` with world +z up and
    /// vertical field of view `fovy_rad`.
    pub fn perspective_z_up(eye: Point3<f64>, target: Point3<f64>, fovy_rad: f64) -> Camera {
        Camera { eye, target, up: Vector3::z(), projection: Projection::Perspective { fovy_rad } }
    }

    /// Camera for the named `view` with `projection`, looking at the origin
    /// from 10 m (use [`Camera::fit_bounds`] to frame something).
    pub fn named(view: View, projection: Projection) -> Camera {
        let (back, up) = view.directions();
        Camera { eye: Point3::from(back * 10.0), target: Point3::origin(), up, projection }
    }

    /// Orthographic camera for `view` framing `bounds` (m) in a
    /// `width`×`height` image with a 10 % margin.
    pub fn ortho_view(view: View, bounds: &Bounds, width: u32, height: u32) -> Camera {
        Camera::named(view, Projection::Orthographic { half_height: 1.0 }).fit_bounds(bounds, width, height, 0.1)
    }

    /// Perspective camera for `view` (vertical field of view `fovy_rad`)
    /// framing `bounds` (m) in a `width`×`height` image with a 10 % margin.
    pub fn perspective_view(view: View, bounds: &Bounds, width: u32, height: u32, fovy_rad: f64) -> Camera {
        Camera::named(view, Projection::Perspective { fovy_rad }).fit_bounds(bounds, width, height, 0.1)
    }

    /// Auto-framing: the same view direction, up vector and projection kind,
    /// moved (and, for orthographic cameras, zoomed) so that all of `bounds`
    /// fits a `width`×`height` image with a relative `margin` (0.1 = 10 %)
    /// on each side. Orthographic: the projected box is centred exactly and
    /// fills the tighter image dimension. Perspective: the bounding sphere of
    /// the box fits the narrower field of view. Empty bounds frame the unit
    /// cube around the origin.
    pub fn fit_bounds(&self, bounds: &Bounds, width: u32, height: u32, margin: f64) -> Camera {
        let bounds = if bounds.is_empty() {
            Bounds::new(Point3::new(-0.5, -0.5, -0.5), Point3::new(0.5, 0.5, 0.5))
        } else {
            *bounds
        };
        let b = self.basis();
        let aspect = width as f64 / height.max(1) as f64;
        let m = 1.0 + margin.max(0.0);
        let c = bounds.center();
        let r = bounds.radius().max(1e-9);
        match self.projection {
            Projection::Orthographic { .. } => {
                let (mut r0, mut r1, mut u0, mut u1) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
                for p in bounds.corners() {
                    let (x, y) = ((p - c).dot(&b.right), (p - c).dot(&b.up));
                    r0 = r0.min(x);
                    r1 = r1.max(x);
                    u0 = u0.min(y);
                    u1 = u1.max(y);
                }
                let target = c + b.right * (0.5 * (r0 + r1)) + b.up * (0.5 * (u0 + u1));
                let half_height = ((u1 - u0) * 0.5).max((r1 - r0) * 0.5 / aspect).max(1e-9) * m;
                let dist = (10.0 * r).max(1.0);
                Camera { eye: target - b.forward * dist, target, up: self.up, projection: Projection::Orthographic { half_height } }
            }
            Projection::Perspective { fovy_rad } => {
                let half_y = (fovy_rad * 0.5).clamp(1e-3, 1.5);
                let half_x = (half_y.tan() * aspect).atan();
                let half = half_y.min(half_x);
                // Sphere fit, but never wider than the box itself needs: a
                // tighter distance from the box corners' projected extent.
                let mut dist = r * m / half.sin();
                let (tx, ty) = (half_x.tan(), half_y.tan());
                let need = bounds.corners().iter().fold(0.0f64, |acc, p| {
                    let d = p - c;
                    let (x, y, z) = (d.dot(&b.right).abs(), d.dot(&b.up).abs(), d.dot(&b.forward));
                    // Distance at which this corner just fits: z + D >= x*m/tx and y*m/ty.
                    acc.max(x * m / tx - z).max(y * m / ty - z)
                });
                if need > 0.0 && need < dist {
                    dist = need.max(r * 1.05);
                }
                Camera { eye: c - b.forward * dist, target: c, up: self.up, projection: self.projection }
            }
        }
    }

    pub(crate) fn basis(&self) -> Basis {
        let mut f = self.target - self.eye;
        if f.norm_squared() < 1e-30 || !f.iter().all(|v| v.is_finite()) {
            f = -Vector3::z();
        }
        let f = f.normalize();
        let mut r = f.cross(&self.up);
        if r.norm_squared() < 1e-18 {
            // `up` parallel to the view direction: pick any perpendicular.
            let alt = if f.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
            r = f.cross(&alt);
        }
        let r = r.normalize();
        let u = r.cross(&f);
        Basis { right: r, up: u, forward: f }
    }

    /// Camera-space coordinates (right, up, depth along the view direction), m.
    pub(crate) fn to_view(self, p: &Point3<f64>) -> Vector3<f64> {
        let b = self.basis();
        let rel = p - self.eye;
        Vector3::new(rel.dot(&b.right), rel.dot(&b.up), rel.dot(&b.forward))
    }

    /// Half of the visible height at view depth `depth` (m), in metres.
    pub(crate) fn half_height_at(&self, depth: f64) -> f64 {
        match self.projection {
            Projection::Orthographic { half_height } => half_height.abs().max(1e-12),
            Projection::Perspective { fovy_rad } => (fovy_rad * 0.5).tan() * depth.max(1e-9),
        }
    }

    /// Pixel coordinates (x right, y down, origin at the top-left corner of the
    /// top-left pixel; pixel centres at +0.5) of world point `p`, for an image
    /// `width`×`height`. Points behind a perspective camera give non-finite or
    /// mirrored values.
    pub fn project(&self, p: &Point3<f64>, width: u32, height: u32) -> (f64, f64) {
        let v = self.to_view(p);
        let aspect = width as f64 / height.max(1) as f64;
        let (nx, ny) = match self.projection {
            Projection::Orthographic { half_height } => (v.x / (half_height * aspect), v.y / half_height),
            Projection::Perspective { fovy_rad } => {
                let t = (fovy_rad * 0.5).tan();
                (v.x / (v.z * t * aspect), v.y / (v.z * t))
            }
        };
        ((nx + 1.0) * 0.5 * width as f64, (1.0 - ny) * 0.5 * height as f64)
    }

    /// World → clip matrix for wgpu (clip z in 0..1) with view-depth range `near..far` (m).
    pub(crate) fn view_proj(&self, width: u32, height: u32, near: f64, far: f64) -> Matrix4<f64> {
        let b = self.basis();
        let e = self.eye.coords;
        #[rustfmt::skip]
        let view = Matrix4::new(
            b.right.x,   b.right.y,   b.right.z,   -b.right.dot(&e),
            b.up.x,      b.up.y,      b.up.z,      -b.up.dot(&e),
            b.forward.x, b.forward.y, b.forward.z, -b.forward.dot(&e),
            0.0, 0.0, 0.0, 1.0,
        );
        let aspect = width as f64 / height.max(1) as f64;
        let proj = match self.projection {
            Projection::Orthographic { half_height } => {
                let sy = 1.0 / half_height;
                let sx = sy / aspect;
                let d = far - near;
                #[rustfmt::skip]
                let m = Matrix4::new(
                    sx, 0.0, 0.0, 0.0,
                    0.0, sy, 0.0, 0.0,
                    0.0, 0.0, 1.0 / d, -near / d,
                    0.0, 0.0, 0.0, 1.0,
                );
                m
            }
            Projection::Perspective { fovy_rad } => {
                let sy = 1.0 / (fovy_rad * 0.5).tan();
                let sx = sy / aspect;
                let d = far - near;
                #[rustfmt::skip]
                let m = Matrix4::new(
                    sx, 0.0, 0.0, 0.0,
                    0.0, sy, 0.0, 0.0,
                    0.0, 0.0, far / d, -far * near / d,
                    0.0, 0.0, 1.0, 0.0,
                );
                m
            }
        };
        proj * view
    }

    pub(crate) fn is_perspective(&self) -> bool {
        matches!(self.projection, Projection::Perspective { .. })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn project_matches_matrix() {
        let cams = [
            Camera::planar_xy(Point3::new(0.3, -0.2, 0.0), 1.5),
            Camera::perspective_z_up(Point3::new(2.0, -3.0, 1.5), Point3::new(0.0, 0.0, 0.4), 0.8),
        ];
        let (w, h) = (640, 360);
        for cam in cams {
            let m = cam.view_proj(w, h, 0.1, 100.0);
            for p in [Point3::new(0.1, 0.2, 0.3), Point3::new(-0.5, 0.4, 0.0)] {
                let c = m * p.to_homogeneous();
                let (nx, ny) = (c.x / c.w, c.y / c.w);
                let (px, py) = cam.project(&p, w, h);
                assert!(((nx + 1.0) * 0.5 * w as f64 - px).abs() < 1e-9);
                assert!(((1.0 - ny) * 0.5 * h as f64 - py).abs() < 1e-9);
            }
        }
        let cam = Camera::planar_xy(Point3::new(1.0, 2.0, 0.0), 1.0);
        let (px, py) = cam.project(&Point3::new(1.0, 3.0, 0.0), w, h);
        assert!((px - 320.0).abs() < 1e-9 && py.abs() < 1e-9);
        let (px, _) = cam.project(&Point3::new(2.0, 2.0, 0.0), w, h);
        assert!((px - (320.0 + 180.0)).abs() < 1e-9);
    }
}
