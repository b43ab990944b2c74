//! CPU tessellation of [`Shape`]s into one indexed triangle list per frame.
//!
//! Triangles are wound counter-clockwise seen from outside (outward normals),
//! so the GPU can cull back faces.

use crate::camera::Camera;
use crate::scene::{GroundShadow, Shape, Style};
use nalgebra::{Point3, Vector3};
use std::f64::consts::PI;

/// GPU vertex: world position (m), unit outward normal, linear RGBA colour.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct Vertex {
    pub pos: [f32; 3],
    pub normal: [f32; 3],
    pub color: [f32; 4],
}

/// Indexed triangles.
#[derive(Default)]
pub(crate) struct Mesh {
    pub vertices: Vec<Vertex>,
    pub indices: Vec<u32>,
}

/// Level of detail: segment count around a round shape of `radius` at `center`,
/// chosen so that polygon edges are ~4 px long on screen (8..=256: a
/// magnified view of a link stays round).
pub(crate) struct Lod<'a> {
    pub camera: &'a Camera,
    pub height_px: u32,
}

impl Lod<'_> {
    fn segments(&self, center: &Point3<f64>, radius: f64) -> usize {
        let depth = self.camera.to_view(center).z;
        let hh = self.camera.half_height_at(depth);
        let r_px = radius.abs() / hh * self.height_px as f64 * 0.5;
        let n = (2.0 * PI * r_px / 4.0).ceil();
        if n.is_finite() { (n as usize).clamp(8, 256) / 4 * 4 } else { 8 }
    }

    /// The side of a pixel (m) at the depth of `p` (0 when not finite).
    fn pixel_size(&self, p: &Point3<f64>) -> f64 {
        let depth = self.camera.to_view(p).z;
        let s = 2.0 * self.camera.half_height_at(depth) / self.height_px as f64;
        if s.is_finite() { s.abs() } else { 0.0 }
    }
}

/// How far (in px) a polyline's centre line may move when points are dropped
/// from it ([`decimate`]).
const POLYLINE_TOLERANCE_PX: f64 = 0.1;
/// The most points [`decimate`] drops in a row (bounds its cost, which grows
/// with the square of a run's length, at ~0.1 ms for 600 points).
const POLYLINE_MAX_RUN: usize = 64;

/// `pts` without the points that lie within `POLYLINE_TOLERANCE_PX` (on
/// screen, at their own depth) of the segment joining the points kept on
/// either side of them: a densely sampled smooth curve (a 600-point trail
/// spans a few hundred pixels) keeps only as many segments as its curvature
/// needs, while its drawing moves by at most a tenth of a pixel. (The demo
/// Puma's 600-point trail keeps 15 points at 1280×720: 352 triangles
/// instead of 9 712, which llvmpipe paid for with ~10 % of the frame.)
fn decimate(pts: &[Point3<f64>], lod: &Lod) -> Vec<Point3<f64>> {
    if pts.len() < 3 {
        return pts.to_vec();
    }
    let tol: Vec<f64> = pts.iter().map(|p| POLYLINE_TOLERANCE_PX * lod.pixel_size(p)).collect();
    let near = |a: &Point3<f64>, b: &Point3<f64>, p: &Point3<f64>, tol: f64| {
        let ab = b - a;
        let l2 = ab.norm_squared();
        let t = if l2 > 0.0 { ((p - a).dot(&ab) / l2).clamp(0.0, 1.0) } else { 0.0 };
        (a + ab * t - p).norm() <= tol
    };
    let mut out = vec![pts[0]];
    let mut k = 0;
    let mut j = 2;
    while j < pts.len() {
        if j - k <= POLYLINE_MAX_RUN && (k + 1..j).all(|i| near(&pts[k], &pts[j], &pts[i], tol[i])) {
            j += 1;
        } else {
            k = j - 1;
            out.push(pts[k]);
            j = k + 2;
        }
    }
    out.push(pts[pts.len() - 1]);
    out
}

fn v3(v: &Vector3<f64>) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// Unit vectors (u, v) with u × v = w, for unit w.
fn perp_basis(w: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let alt = if w.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let u = w.cross(&alt).normalize();
    let v = w.cross(&u);
    (u, v)
}

impl Mesh {
    pub fn clear(&mut self) {
        self.vertices.clear();
        self.indices.clear();
    }

    fn vert(&mut self, p: Vector3<f64>, n: Vector3<f64>, color: [f32; 4]) -> u32 {
        let i = self.vertices.len() as u32;
        self.vertices.push(Vertex { pos: v3(&p), normal: v3(&n), color });
        i
    }

    /// Connects `rings` consecutive rings of `seg + 1` vertices each (the last
    /// duplicates the first), starting at vertex `base`, ring k+1 being further
    /// along the axis w than ring k and θ running counter-clockwise about w.
    fn stitch(&mut self, base: u32, rings: usize, seg: usize) {
        let stride = (seg + 1) as u32;
        for k in 0..rings.saturating_sub(1) as u32 {
            for j in 0..seg as u32 {
                let a = base + k * stride + j;
                let b = a + 1;
                let c = a + stride + 1;
                let d = a + stride;
                self.indices.extend_from_slice(&[a, b, c, a, c, d]);
            }
        }
    }

    /// Appends a shape tessellated for `lod`, coloured with linear RGBA `color`.
    pub fn add_shape(&mut self, shape: &Shape, color: [f32; 4], lod: &Lod) {
        match shape {
            Shape::Capsule { a, b, radius } => self.capsule(a, b, *radius, color, lod),
            Shape::Sphere { center, radius } => self.capsule(center, center, *radius, color, lod),
            Shape::Cylinder { a, b, radius } => self.cylinder(a, b, *radius, color, lod),
            Shape::Cone { base, apex, radius } => self.cone(base, apex, *radius, color, lod),
            Shape::Polyline { points, radius } => self.polyline(points, *radius, color, lod),
            Shape::TriMesh { vertices, indices } => {
                for t in indices {
                    let Some(p) = t.iter().map(|&i| vertices.get(i as usize).map(|p| p.coords)).collect::<Option<Vec<_>>>() else {
                        continue;
                    };
                    let n = (p[1] - p[0]).cross(&(p[2] - p[0]));
                    let len = n.norm();
                    if !(len > 1e-300 && len.is_finite()) {
                        continue;
                    }
                    let n = n / len;
                    // Both sides, each with its own outward normal.
                    for (order, nn) in [([0usize, 1, 2], n), ([0, 2, 1], -n)] {
                        let base = self.vertices.len() as u32;
                        for k in order {
                            self.vert(p[k], nn, color);
                        }
                        self.indices.extend_from_slice(&[base, base + 1, base + 2]);
                    }
                }
            }
            Shape::Cuboid { pose, half_extents } => {
                let rot = pose.rotation.to_rotation_matrix();
                let c = pose.translation.vector;
                let h = half_extents.abs();
                let axes = [rot.matrix().column(0).into_owned(), rot.matrix().column(1).into_owned(), rot.matrix().column(2).into_owned()];
                for i in 0..3 {
                    for sign in [1.0, -1.0] {
                        let n = axes[i] * sign;
                        // Tangents s, t with s × t = n.
                        let (s, hs) = (axes[(i + 1) % 3] * sign, h[(i + 1) % 3]);
                        let (t, ht) = (axes[(i + 2) % 3], h[(i + 2) % 3]);
                        let fc = c + n * h[i];
                        let base = self.vertices.len() as u32;
                        for (ds, dt) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
                            self.vert(fc + s * (ds * hs) + t * (dt * ht), n, color);
                        }
                        self.indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
                    }
                }
            }
        }
    }

    fn capsule(&mut self, a: &Point3<f64>, b: &Point3<f64>, radius: f64, color: [f32; 4], lod: &Lod) {
        let r = radius.abs();
        let ab = b - a;
        let len = ab.norm();
        let sphere = len < 1e-12 || !len.is_finite();
        let w = if sphere { Vector3::z() } else { ab / len };
        let (u, v) = perp_basis(&w);
        let seg = lod.segments(&nalgebra::center(a, b), r);
        let quarter = (seg / 4).max(2);
        let base = self.vertices.len() as u32;
        let mut rings = 0;
        // Lower hemisphere around a (φ from -π/2 to 0), then upper around b (0 to π/2).
        let halves: &[(Point3<f64>, f64)] = if sphere { &[(*a, -0.5 * PI)] } else { &[(*a, -0.5 * PI), (*b, 0.0)] };
        let nrings_half = if sphere { 2 * quarter } else { quarter };
        for &(c, phi0) in halves {
            let span = if sphere { PI } else { 0.5 * PI };
            for i in 0..=nrings_half {
                let phi = phi0 + span * i as f64 / nrings_half as f64;
                let (sp, cp) = phi.sin_cos();
                for j in 0..=seg {
                    let th = 2.0 * PI * j as f64 / seg as f64;
                    let (st, ct) = th.sin_cos();
                    let n = (u * ct + v * st) * cp + w * sp;
                    self.vert(c.coords + n * r, n, color);
                }
                rings += 1;
            }
        }
        self.stitch(base, rings, seg);
    }

    /// Tube through `points`: runs of segments that turn by less than ~40° at
    /// each vertex are swept as one smooth tube (parallel-transported rings);
    /// sharper corners and both ends get a ball.
    fn polyline(&mut self, points: &[Point3<f64>], radius: f64, color: [f32; 4], lod: &Lod) {
        let r = radius.abs();
        let mut pts: Vec<Point3<f64>> = Vec::with_capacity(points.len());
        for p in points.iter().filter(|p| p.coords.iter().all(|v| v.is_finite())) {
            if pts.last().is_none_or(|q| (p - q).norm() > 1e-12) {
                pts.push(*p);
            }
        }
        if pts.is_empty() || !(r > 0.0 && r.is_finite()) {
            return;
        }
        if pts.len() == 1 {
            self.capsule(&pts[0], &pts[0], r, color, lod);
            return;
        }
        let pts = decimate(&pts, lod);
        let seg = lod.segments(&pts[0], r).max(8);
        let dirs: Vec<Vector3<f64>> = pts.windows(2).map(|w| (w[1] - w[0]).normalize()).collect();
        let mut start = 0; // first point of the current run
        while start + 1 < pts.len() {
            // Extend the run while the turn at point `end` is gentle.
            let mut end = start + 1;
            while end + 1 < pts.len() && dirs[end - 1].dot(&dirs[end]) > 0.77 {
                end += 1;
            }
            let base = self.vertices.len() as u32;
            let (mut u, _) = perp_basis(&dirs[start]);
            for i in start..=end {
                let t = if i == start {
                    dirs[start]
                } else if i == end {
                    dirs[end - 1]
                } else {
                    (dirs[i - 1] + dirs[i]).normalize()
                };
                u = (u - t * u.dot(&t)).normalize();
                let v = t.cross(&u);
                for j in 0..=seg {
                    let th = 2.0 * PI * j as f64 / seg as f64;
                    let (st, ct) = th.sin_cos();
                    let n = u * ct + v * st;
                    self.vert(pts[i].coords + n * r, n, color);
                }
            }
            self.stitch(base, end - start + 1, seg);
            self.capsule(&pts[start], &pts[start], r, color, lod);
            start = end;
        }
        let last = pts[pts.len() - 1];
        self.capsule(&last, &last, r, color, lod);
    }

    fn cone(&mut self, a: &Point3<f64>, b: &Point3<f64>, radius: f64, color: [f32; 4], lod: &Lod) {
        let r = radius.abs();
        let ab = b - a;
        let h = ab.norm();
        if !(h > 1e-12 && h.is_finite()) {
            return;
        }
        let w = ab / h;
        let (u, v) = perp_basis(&w);
        let seg = lod.segments(a, r);
        let ring = |j: usize| {
            let th = 2.0 * PI * j as f64 / seg as f64;
            let (st, ct) = th.sin_cos();
            u * ct + v * st
        };
        // Side: base ring, then a ring of apex copies (each with its own normal).
        let base = self.vertices.len() as u32;
        for (c, rr) in [(a, r), (b, 0.0)] {
            for j in 0..=seg {
                let rho = ring(j);
                let n = (rho * h + w * r).normalize();
                self.vert(c.coords + rho * rr, n, color);
            }
        }
        self.stitch(base, 2, seg);
        self.disc(a, -w, r, seg, &ring, color, true);
    }

    /// Flat disc at `c` with normal `n` (= -w when `flip`, +w otherwise).
    #[allow(clippy::too_many_arguments)]
    fn disc(&mut self, c: &Point3<f64>, n: Vector3<f64>, r: f64, seg: usize, ring: &dyn Fn(usize) -> Vector3<f64>, color: [f32; 4], flip: bool) {
        let centre = self.vert(c.coords, n, color);
        let first = self.vertices.len() as u32;
        for j in 0..seg {
            self.vert(c.coords + ring(j) * r, n, color);
        }
        for j in 0..seg as u32 {
            let p = first + j;
            let q = first + (j + 1) % seg as u32;
            if flip {
                self.indices.extend_from_slice(&[centre, q, p]);
            } else {
                self.indices.extend_from_slice(&[centre, p, q]);
            }
        }
    }

    fn cylinder(&mut self, a: &Point3<f64>, b: &Point3<f64>, radius: f64, color: [f32; 4], lod: &Lod) {
        let r = radius.abs();
        let ab = b - a;
        let len = ab.norm();
        if !(len > 1e-12 && len.is_finite()) {
            return;
        }
        let w = ab / len;
        let (u, v) = perp_basis(&w);
        let seg = lod.segments(&nalgebra::center(a, b), r);
        let ring = |j: usize| {
            let th = 2.0 * PI * j as f64 / seg as f64;
            let (st, ct) = th.sin_cos();
            u * ct + v * st
        };
        // Side.
        let base = self.vertices.len() as u32;
        for c in [a, b] {
            for j in 0..=seg {
                let n = ring(j);
                self.vert(c.coords + n * r, n, color);
            }
        }
        self.stitch(base, 2, seg);
        // Caps.
        self.disc(a, -w, r, seg, &ring, color, true);
        self.disc(b, w, r, seg, &ring, color, false);
    }
}

/// Per-frame geometry in one mesh: solids, then the ground-shadow blobs,
/// then ghosts.
#[derive(Default)]
pub(crate) struct FrameMesh {
    pub mesh: Mesh,
    /// Index count of the solid part (shadow indices follow).
    pub solid_indices: u32,
    /// Index count of solids and shadows together (ghost indices follow).
    pub shadow_end: u32,
    /// Index count up to the end of the ghosts (overlay indices follow).
    pub ghost_end: u32,
}

impl FrameMesh {
    pub fn build(&mut self, list: &crate::scene::DrawList, lod: &Lod) {
        self.mesh.clear();
        for pass in [Style::Solid, Style::Ghost, Style::Overlay] {
            for it in list.items.iter().filter(|it| it.material.style == pass) {
                let mut c = it.material.color.to_linear();
                if pass == Style::Ghost {
                    c[3] = c[3].min(Style::GHOST_MAX_ALPHA);
                } else {
                    c[3] = 1.0;
                }
                self.mesh.add_shape(&it.shape, c, lod);
            }
            if pass == Style::Solid {
                self.solid_indices = self.mesh.indices.len() as u32;
                if let Some(sh) = &list.shadow {
                    let casters = || list.items.iter().filter(|it| it.material.style == Style::Solid).filter_map(|it| sh.caster(&it.shape));
                    let thickest = casters().fold(0.0f64, |m, (_, _, r)| m.max(r));
                    for (a, b, r) in casters().filter(|c| c.2 >= GroundShadow::THIN * thickest) {
                        self.mesh.shadow_blob(sh, &a, &b, r, lod);
                    }
                }
                self.shadow_end = self.mesh.indices.len() as u32;
            }
            if pass == Style::Ghost {
                self.ghost_end = self.mesh.indices.len() as u32;
            }
        }
    }
}

impl Mesh {
    /// The soft blob ([`GroundShadow`]) a caster with axis a→b (a = b for a
    /// round one) and radius `r` throws on the shadow plane: a stadium along
    /// the projected axis with round ends, or a disc. Vertex colour: red =
    /// falloff parameter (1 on the axis, 0 on the rim; the shader smooths it),
    /// alpha = the blob's opacity there.
    fn shadow_blob(&mut self, sh: &GroundShadow, a: &Point3<f64>, b: &Point3<f64>, r: f64, lod: &Lod) {
        let n = sh.plane.rotation * Vector3::z();
        let (pa, pb) = match (sh.blob(a, r), sh.blob(b, r)) {
            (None, None) => return,
            (Some(x), None) | (None, Some(x)) => (x, x),
            (Some(x), Some(y)) => (x, y),
        };
        let vert = |m: &mut Mesh, p: Vector3<f64>, t: f32, alpha: f32| m.vert(p, n, [t, 0.0, 0.0, alpha]);
        let d = pb.0 - pa.0;
        let len = d.norm();
        if len <= 1e-6 * (pa.1 + pb.1) {
            // Axis along the normal (or a round caster): a disc per distinct
            // end — a standing cylinder gets its tight contact shadow and the
            // faint wide one of its top.
            let (u, v) = perp_basis(&n);
            let ends: &[(Point3<f64>, f64, f32)] = if pa == pb { &[pa] } else { &[pa, pb] };
            for &(c, w, alpha) in ends {
                let seg = lod.segments(&c, w);
                let centre = vert(self, c.coords, 1.0, alpha);
                let first = self.vertices.len() as u32;
                for j in 0..seg {
                    let th = 2.0 * PI * j as f64 / seg as f64;
                    vert(self, c.coords + (u * th.cos() + v * th.sin()) * w, 0.0, alpha);
                }
                for j in 0..seg as u32 {
                    self.indices.extend_from_slice(&[centre, first + j, first + (j + 1) % seg as u32]);
                }
            }
            return;
        }
        let u = d / len;
        let side = n.cross(&u);
        let (ca, wa, aa) = pa;
        let (cb, wb, ab) = pb;
        let a0 = vert(self, ca.coords, 1.0, aa);
        let ap = vert(self, ca.coords + side * wa, 0.0, aa);
        let am = vert(self, ca.coords - side * wa, 0.0, aa);
        let b0 = vert(self, cb.coords, 1.0, ab);
        let bp = vert(self, cb.coords + side * wb, 0.0, ab);
        let bm = vert(self, cb.coords - side * wb, 0.0, ab);
        self.indices.extend_from_slice(&[am, bm, b0, am, b0, a0, a0, b0, bp, a0, bp, ap]);
        // Round ends: half fans from +side over ∓u to −side.
        for (c0, c, w, alpha, out) in [(a0, ca, wa, aa, -u), (b0, cb, wb, ab, u)] {
            let half = (lod.segments(&c, w) / 2).max(4);
            let first = self.vertices.len() as u32;
            for k in 0..=half {
                let th = PI * k as f64 / half as f64;
                vert(self, c.coords + (side * th.cos() + out * th.sin()) * w, 0.0, alpha);
            }
            for k in 0..half as u32 {
                self.indices.extend_from_slice(&[c0, first + k, first + k + 1]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Isometry3, UnitQuaternion};

    fn check_winding(m: &Mesh) {
        let mut good = 0;
        for t in m.indices.chunks(3) {
            let p: Vec<Vector3<f32>> = t.iter().map(|&i| Vector3::from(m.vertices[i as usize].pos)).collect();
            let n: Vector3<f32> = t.iter().map(|&i| Vector3::from(m.vertices[i as usize].normal)).sum();
            let g = (p[1] - p[0]).cross(&(p[2] - p[0]));
            if g.norm() < 1e-9 {
                continue; // degenerate (pole) triangle
            }
            assert!(g.dot(&n) > 0.0, "triangle wound inwards");
            good += 1;
        }
        assert!(good > 0);
    }

    #[test]
    fn all_shapes_wound_outwards() {
        let cam = Camera::planar_xy(Point3::origin(), 1.0);
        let lod = Lod { camera: &cam, height_px: 720 };
        let pose = Isometry3::from_parts(
            nalgebra::Translation3::new(0.1, 0.2, 0.3),
            UnitQuaternion::from_euler_angles(0.3, -0.5, 1.1),
        );
        let shapes = [
            Shape::Capsule { a: Point3::new(0.0, 0.0, 0.0), b: Point3::new(0.5, 0.3, -0.2), radius: 0.1 },
            Shape::Sphere { center: Point3::new(0.1, 0.0, 0.0), radius: 0.2 },
            Shape::Cylinder { a: Point3::new(0.0, 0.0, 0.0), b: Point3::new(0.0, 0.0, 0.1), radius: 0.2 },
            Shape::Cylinder { a: Point3::new(1.0, 0.0, 0.0), b: Point3::new(0.0, 0.0, 0.1), radius: 0.2 },
            Shape::Cuboid { pose, half_extents: Vector3::new(0.1, 0.2, 0.3) },
            Shape::Cone { base: Point3::new(0.2, 0.1, 0.0), apex: Point3::new(-0.3, 0.4, 0.5), radius: 0.1 },
        ];
        for s in &shapes {
            let mut m = Mesh::default();
            m.add_shape(s, [1.0; 4], &lod);
            check_winding(&m);
        }
    }

    /// Distance from `p` to the polyline `pts`.
    fn distance_to(pts: &[Point3<f64>], p: &Point3<f64>) -> f64 {
        pts.windows(2)
            .map(|w| {
                let ab = w[1] - w[0];
                let t = ((p - w[0]).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
                (w[0] + ab * t - p).norm()
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn decimated_polylines_stay_within_a_tenth_of_a_pixel() {
        let cam = Camera::perspective_z_up(Point3::new(2.0, -2.0, 1.5), Point3::origin(), 0.6);
        let lod = Lod { camera: &cam, height_px: 720 };
        // A straight run keeps its ends and one point per POLYLINE_MAX_RUN.
        let line: Vec<Point3<f64>> = (0..600).map(|k| Point3::new(-0.5 + k as f64 / 599.0, 0.2, 0.1)).collect();
        let kept = decimate(&line, &lod);
        assert_eq!(kept.len(), 2 + 599 / POLYLINE_MAX_RUN);
        assert_eq!((kept[0], kept[kept.len() - 1]), (line[0], line[599]));
        // A densely sampled curve (a 3 s trail of a tool tip, say) keeps far
        // fewer points, every original point stays within 0.1 px of the
        // result, and the ends and a sharp corner are kept.
        let mut curve: Vec<Point3<f64>> = (0..600).map(|k| {
            let s = k as f64 / 599.0 * 3.0;
            Point3::new(0.3 * (1.3 * s).cos(), 0.25 * (0.9 * s).sin(), 0.1 * (2.1 * s).sin())
        }).collect();
        curve.push(Point3::new(0.0, 0.0, 0.6));
        let kept = decimate(&curve, &lod);
        assert!(kept.len() < curve.len() / 4 && kept.len() > 8, "{} of {} points kept", kept.len(), curve.len());
        assert_eq!((kept[0], kept[kept.len() - 1], kept[kept.len() - 2]), (curve[0], curve[600], curve[599]));
        for p in &curve {
            assert!(distance_to(&kept, p) <= POLYLINE_TOLERANCE_PX * lod.pixel_size(p) * (1.0 + 1e-9));
        }
    }
}
