//! The back-to-front order of the translucent triangles and sprites: an LSD radix depth sort
//! kept from frame to frame, and the runs that interleave the two kinds in one depth order.

use super::GpuScene;
use crate::camera::Camera;
use egui_wgpu::wgpu;
use glam::Vec3;
use rayon::prelude::*;

impl GpuScene {
    /// Re-sorts the translucent triangles and points back to front when the rotation changed.
    pub(super) fn sort_for(&mut self, queue: &wgpu::Queue, cam: &Camera) {
        if self.sorted_for == Some(cam.rotation) {
            return;
        }
        self.sorted_for = Some(cam.rotation);
        let r = cam.rotation.row(2);
        let depth = |c: &[f32; 3]| r.dot(Vec3::from(*c));
        if self.n_blend > 1 {
            self.tri_sort.sort(&mut self.blend_tris, |t| depth(&t.0));
            let o = self.n_opaque as usize;
            for (dst, t) in self.order_host[o..o + self.blend_tris.len()]
                .iter_mut()
                .zip(&self.blend_tris)
            {
                *dst = t.1;
            }
            queue.write_buffer(
                &self.order,
                4 * o as u64,
                bytemuck::cast_slice(&self.order_host[o..o + self.blend_tris.len()]),
            );
        }
        if self.n_pt_blend > 1 {
            self.pt_sort.sort(&mut self.blend_pts, |t| depth(&t.0));
            self.inst_dirty = true;
        }
        self.order_gen += 1;
        let (nt, np) = (self.blend_tris.len() as u32, self.blend_pts.len() as u32);
        self.blend_runs = if nt > 0 && np > 0 {
            let dt: Vec<f32> = self.blend_tris.par_iter().map(|t| depth(&t.0)).collect();
            let dp: Vec<f32> = self.blend_pts.par_iter().map(|t| depth(&t.0)).collect();
            blend_runs(&dt, &dp)
        } else if nt > 0 {
            vec![(false, 0, nt)]
        } else if np > 0 {
            vec![(true, 0, np)]
        } else {
            vec![]
        };
    }
}

/// Sorts by depth, back to front, keeping its buffers from frame to frame (a million points'
/// fresh buffers cost page faults every frame).
pub(super) struct DepthSort<T> {
    a: Vec<(u32, u32)>,
    b: Vec<(u32, u32)>,
    spare: Vec<T>,
}

impl<T> Default for DepthSort<T> {
    fn default() -> Self {
        DepthSort {
            a: vec![],
            b: vec![],
            spare: vec![],
        }
    }
}

impl<T: Copy + Send + Sync> DepthSort<T> {
    /// Sorts `items` by `depth` ascending (back to front), ties in their previous order: an
    /// LSD radix sort of (order-preserving key bits, index) pairs in three 11-bit passes, the
    /// keys computed once (a comparison sort would recompute two depths per comparison).
    pub(super) fn sort(&mut self, items: &mut Vec<T>, depth: impl Fn(&T) -> f32 + Sync) {
        const BITS: u32 = 11;
        const BUCKETS: usize = 1 << BITS;
        if items.len() < 2 {
            return;
        }
        // f32 total order as u32 order: flip all bits of negatives, the sign bit of positives
        let key = |d: f32| {
            let b = d.to_bits();
            if b >> 31 == 1 {
                !b
            } else {
                b | 0x8000_0000
            }
        };
        let (a, b) = (&mut self.a, &mut self.b);
        items
            .par_iter()
            .enumerate()
            .map(|(i, t)| (key(depth(t)), i as u32))
            .collect_into_vec(a);
        let mut counts = vec![[0usize; BUCKETS]; 3];
        for &(k, _) in a.iter() {
            for (pass, c) in counts.iter_mut().enumerate() {
                c[((k >> (BITS * pass as u32)) as usize) & (BUCKETS - 1)] += 1;
            }
        }
        b.resize(a.len(), (0, 0));
        for (pass, c) in counts.iter().enumerate() {
            let shift = BITS * pass as u32;
            if c.contains(&a.len()) {
                continue; // all keys share these bits
            }
            let mut next = [0usize; BUCKETS];
            let mut sum = 0;
            for (n, &k) in next.iter_mut().zip(c) {
                *n = sum;
                sum += k;
            }
            for &e in a.iter() {
                let d = ((e.0 >> shift) as usize) & (BUCKETS - 1);
                b[next[d]] = e;
                next[d] += 1;
            }
            std::mem::swap(a, b);
        }
        let old = &*items;
        a.par_iter()
            .map(|&(_, i)| old[i as usize])
            .collect_into_vec(&mut self.spare);
        std::mem::swap(items, &mut self.spare);
    }
}

/// The most draw calls the translucent parts take per frame (`blend_runs`).
const MAX_BLEND_RUNS: usize = 512;

/// Interleaves two back-to-front sorted depth lists (translucent triangles `dt`, sprites
/// `dp`) into runs `(points?, first, end)` drawn in turn, so that sprites and triangles blend
/// in one depth order. Depths are binned into `MAX_BLEND_RUNS / 2` slabs, within a slab the
/// triangles first: at most `MAX_BLEND_RUNS` draws, exact whenever the two kinds do not share
/// a slab.
fn blend_runs(dt: &[f32], dp: &[f32]) -> Vec<(bool, u32, u32)> {
    let (nt, np) = (dt.len(), dp.len());
    if nt == 0 || np == 0 {
        return match (nt, np) {
            (0, 0) => vec![],
            (_, 0) => vec![(false, 0, nt as u32)],
            _ => vec![(true, 0, np as u32)],
        };
    }
    let lo = dt[0].min(dp[0]);
    let hi = dt[nt - 1].max(dp[np - 1]);
    let slabs = (MAX_BLEND_RUNS / 2) as f32;
    let scale = if hi > lo { slabs / (hi - lo) } else { 0.0 };
    let bin = |d: f32| (((d - lo) * scale) as usize).min(MAX_BLEND_RUNS / 2 - 1);
    let (mut i, mut j, mut runs) = (0, 0, vec![]);
    while i < nt || j < np {
        if j == np || (i < nt && bin(dt[i]) <= bin(dp[j])) {
            let s = i;
            while i < nt && (j == np || bin(dt[i]) <= bin(dp[j])) {
                i += 1;
            }
            runs.push((false, s as u32, i as u32));
        } else {
            let s = j;
            while j < np && (i == nt || bin(dp[j]) < bin(dt[i])) {
                j += 1;
            }
            runs.push((true, s as u32, j as u32));
        }
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::{blend_runs, DepthSort, MAX_BLEND_RUNS};

    #[test]
    fn depth_sort_orders_like_total_cmp_and_keeps_ties_in_order() {
        let d: Vec<f32> = (0..5000)
            .map(|i| ((i * 7919) % 1013) as f32 * 0.37 - 150.0)
            .chain([0.0, -0.0, f32::MAX, f32::MIN, 1e-30, -1e-30])
            .collect();
        let mut items: Vec<(f32, u32)> =
            d.iter().enumerate().map(|(i, &x)| (x, i as u32)).collect();
        let mut want = items.clone();
        want.sort_by(|a, b| a.0.total_cmp(&b.0)); // stable
        let mut sorter = DepthSort::default();
        sorter.sort(&mut items, |t| t.0);
        assert_eq!(items, want);
        // again, from the sorted order with reused buffers
        items.reverse();
        let mut want = items.clone();
        want.sort_by(|a, b| a.0.total_cmp(&b.0));
        sorter.sort(&mut items, |t| t.0);
        assert_eq!(items, want);
    }

    #[test]
    fn blend_runs_interleave_in_depth_order_and_stay_bounded() {
        assert!(blend_runs(&[], &[]).is_empty());
        assert_eq!(blend_runs(&[0.0, 1.0], &[]), vec![(false, 0, 2)]);
        assert_eq!(blend_runs(&[], &[0.5]), vec![(true, 0, 1)]);
        // Sprites between triangles, well apart: exact order.
        let runs = blend_runs(&[0.0, 0.1, 0.9, 1.0], &[0.5, 0.6]);
        assert_eq!(runs, vec![(false, 0, 2), (true, 0, 2), (false, 2, 4)]);
        // Finely interleaved: every item once, in order per kind, runs capped.
        let dt: Vec<f32> = (0..10_000).map(|i| i as f32 * 2.0).collect();
        let dp: Vec<f32> = (0..10_000).map(|i| i as f32 * 2.0 + 1.0).collect();
        let runs = blend_runs(&dt, &dp);
        assert!(runs.len() <= MAX_BLEND_RUNS, "{}", runs.len());
        for kind in [false, true] {
            let mut next = 0;
            for &(k, a, b) in runs.iter().filter(|r| r.0 == kind) {
                assert!(k == kind && a == next && b > a);
                next = b;
            }
            assert_eq!(next, 10_000);
        }
    }
}
