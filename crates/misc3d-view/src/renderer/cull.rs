//! Hidden-face culling of closed opaque meshes: the closure tests (`misc3d_core::closure`, on
//! a background thread after each upload) and when culling keeps the picture.

use egui_wgpu::wgpu;
use glam::{Mat4, Vec3};
use std::sync::{Arc, OnceLock};

/// The closure tests of an upload's uniform meshes (`Hidden`): each mesh's vertices and
/// faces, and where its answer goes.
pub(super) type ClosureJobs = Vec<(Arc<OnceLock<Option<Hidden>>>, Vec<[f32; 3]>, Vec<[u32; 3]>)>;

/// Queues the closure test of `m` in `jobs`; returns where its answer will be.
pub(super) fn queue_hidden(
    jobs: &mut ClosureJobs,
    m: &crate::scene::Mesh,
) -> Arc<OnceLock<Option<Hidden>>> {
    let cell = Arc::new(OnceLock::new());
    jobs.push((cell.clone(), m.vertices.clone(), m.faces.clone()));
    cell
}

/// Runs `jobs` one after the other on one thread of their own (however many meshes a scene
/// has), for a camera of orientation sign `negative`; a panic answers "not closed".
pub(super) fn spawn_hidden(jobs: ClosureJobs, negative: bool) {
    if jobs.is_empty() {
        return;
    }
    let cells: Vec<_> = jobs.iter().map(|j| j.0.clone()).collect();
    let run = move || {
        for (out, vertices, faces) in jobs {
            let h = std::panic::catch_unwind(|| Hidden::of(&vertices, &faces, negative));
            let _ = out.set(h.unwrap_or(None));
        }
    };
    if std::thread::Builder::new()
        .name("misc3d closure tests".into())
        .spawn(run)
        .is_err()
    {
        for c in cells {
            let _ = c.set(None);
        }
    }
}

/// Hidden-face culling of a closed opaque mesh (`misc3d_core::closure`): seen from outside
/// every solid it bounds, each of its triangles that face away from the eye lies behind one
/// that faces it (the first surface a ray from the eye crosses, it enters), so a pipeline that
/// culls them draws the same picture for about half the work.
#[derive(Debug)]
pub(super) struct Hidden {
    /// The face to cull.
    pub(super) face: wgpu::Face,
    /// The sign of `det(proj · view)` the face was chosen for (negative: a mirror would swap
    /// the faces).
    negative: bool,
    /// The mesh's data box.
    lo: Vec3,
    hi: Vec3,
    /// The welding tolerance in data units (0: closed as indexed): the surface may have holes
    /// of about this size.
    tol: f32,
}

impl Hidden {
    /// Welding tolerance, relative to the mesh's extent: more than the rounding of `f32`
    /// coordinates (a UV sphere's seam at `2π` and poles at `sin π` computed in `f32` miss
    /// each other by ~1e-7 of its size).
    const REL_TOL: f32 = 1e-6;

    /// How to cull the hidden faces of the mesh `(vertices, faces)` for a camera of
    /// orientation sign `negative`, when it is closed.
    pub(super) fn of(vertices: &[[f32; 3]], faces: &[[u32; 3]], negative: bool) -> Option<Hidden> {
        let (mut lo, mut hi) = (Vec3::INFINITY, Vec3::NEG_INFINITY);
        for v in vertices {
            lo = lo.min(Vec3::from(*v));
            hi = hi.max(Vec3::from(*v));
        }
        let tol = Self::REL_TOL * (hi - lo).max_element();
        let closed = misc3d_core::closure::closed_facing(vertices, faces, tol)?;
        // Normalised device coordinates are left-handed (depth grows away from the eye), so
        // triangles facing out of a solid and towards the eye turn counter-clockwise on the
        // screen (y up, wgpu's front face) exactly when the map reverses orientation.
        let outward = closed.facing == misc3d_core::closure::Facing::Outward;
        let face = if outward == negative {
            wgpu::Face::Back
        } else {
            wgpu::Face::Front
        };
        Some(Hidden {
            face,
            negative,
            lo,
            hi,
            tol: if closed.welded { tol } else { 0.0 },
        })
    }

    /// Whether culling keeps the picture under the clip transform `m` (data to clip space) on
    /// a target of `size` pixels: the orientation is the one the face was chosen for, the
    /// mesh's box lies between the near and far planes (nothing clipped open, and the eye
    /// outside the box), and welded holes stay under 1/64 pixel.
    pub(super) fn applies(&self, m: Mat4, size: [u32; 2]) -> bool {
        if (m.determinant() < 0.0) != self.negative {
            return false;
        }
        let (mut wmin, mut ndc) = (f32::INFINITY, 0f32);
        for k in 0..8 {
            let pick = |bit: u32, a: f32, b: f32| if k & bit == 0 { a } else { b };
            let c = Vec3::new(
                pick(1, self.lo.x, self.hi.x),
                pick(2, self.lo.y, self.hi.y),
                pick(4, self.lo.z, self.hi.z),
            );
            let p = m * c.extend(1.0);
            if !(p.w > 0.0 && p.z > 1e-4 * p.w && p.z < (1.0 - 1e-4) * p.w) {
                return false;
            }
            wmin = wmin.min(p.w);
            ndc = ndc.max((p.x / p.w).abs()).max((p.y / p.w).abs());
        }
        if self.tol > 0.0 {
            // d(x / w) <= (|row x| + |x / w| |row w|) |d| / w, per screen axis
            let (rx, ry, rw) = (m.row(0), m.row(1), m.row(3));
            let len = |r: glam::Vec4| r.truncate().length();
            let span = |r: glam::Vec4, px: u32| {
                (len(r) + ndc * len(rw)) * self.tol * 3f32.sqrt() / wmin * px as f32 * 0.5
            };
            if span(rx, size[0]).max(span(ry, size[1])) > 1.0 / 64.0 {
                return false;
            }
        }
        true
    }
}
