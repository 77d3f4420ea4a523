//! Isosurfaces of 3D arrays: marching cubes 33 on the trilinear interpolant.
//!
//! [`contour`] reads the volume in its own element type and memory order (any strides, no
//! copy), walks it slab by slab along its slowest axis (slabs in parallel), and writes an
//! indexed mesh: one vertex per cut grid edge, shared by every triangle that uses it, with a
//! normal from the field's gradient (central differences at the edge's ends, interpolated),
//! oriented toward decreasing values; triangles are wound so that `(b - a) × (c - b)` points
//! the same way (misc3d's convention).
//!
//! Topology is that of the trilinear interpolant (MC33): ambiguous faces follow the asymptotic
//! decider, computed from the face's four values alone (so both cells agree), and the interior
//! test ([`interior`]) decides the tunnels. The triangulations are generated ([`table`]).
//!
//! Ties: a grid value equal to the level counts as below it (`value > level` is inside); a
//! face saddle equal to the level joins the corners below it, and so does an interior saddle.
//! Cells with a NaN corner, or a masked-out one, are skipped.
//!
//! Vertex ids follow Flying Edges: per plane (x and y edges) and per slab (z edges), the edges
//! that carry a vertex are marked in bitmaps (`EdgeIds`); their owner creates the vertices
//! in rank order and writes each one's id at its edge's place in a plane of ids, where the
//! cells read it (one load per edge: no ranks to count per cell). Each chunk of slabs writes its
//! own small output (pooled between calls), appended to the mesh in order as soon as the
//! chunks before it are; references into the next chunk's first plane are ranks there.

pub mod block;
mod interior;
pub mod reuse;
pub(crate) mod table;

use ndarray::{s, ArrayView3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};
use wide::{f32x4, i16x8, i32x4, i8x16, u8x16};

use crate::error::{Error, Result};

/// A volume element that converts to `f64` for comparison with the level.
pub trait Sample: Copy + Send + Sync {
    /// The value as `f64`.
    fn to_f64(self) -> f64;

    /// The sign codes of a row: bit 0 set where the value is above `level`, bit 1 where it
    /// is not NaN; and its bits 0 in `bits`, 64 per word (see [`pack_above`]). Returns the
    /// AND and the OR of the codes.
    #[inline]
    fn codes(row: &[Self], level: f64, out: &mut [u8], bits: &mut [u64]) -> [u8; 2] {
        for (o, &v) in out.iter_mut().zip(row) {
            *o = sign_code(v, level);
        }
        pack_above(out, bits);
        and_or(out)
    }

    /// The above-the-level bits of a row alone (as [`Sample::codes`] makes them); returns
    /// whether no value is NaN.
    #[inline]
    fn above(row: &[Self], level: f64, bits: &mut [u64]) -> bool {
        bits.fill(0);
        let mut valid = true;
        for (i, &v) in row.iter().enumerate() {
            let c = sign_code(v, level);
            bits[i / 64] |= u64::from(c & 1) << (i % 64);
            valid &= c & 2 != 0;
        }
        valid
    }
}

/// The level as the `f32` threshold of `f32` values: `v > level` exactly when `v` is above
/// the largest `f32` not above `level`.
fn f32_threshold(level: f64) -> f32 {
    let a = level as f32;
    if f64::from(a) > level {
        a.next_down()
    } else {
        a
    }
}

/// The stand-in for an infinite value (less the level) in the arithmetic of a cell's face
/// decider and interior test.
///
/// `+inf` is above every finite level and `-inf` below (as numpy's comparisons say), so the
/// sign codes take infinities as they are; but `inf / inf`, `inf - inf` and `0 * inf` are NaN,
/// which would stall the interior test's sweep (and put vertices at NaN). There an infinite
/// value is `±INF_STAND_IN`: far beyond the values data hold, small enough that products of
/// two of them and their sums stay finite; every decision is then the same deterministic one
/// for the two cells that share a face, so the mesh stays closed. (The edge points themselves
/// are placed exactly: see [`Ctx::edge_point_raw`].)
const INF_STAND_IN: f64 = 1e150;

/// `r`, with an infinity replaced by [`INF_STAND_IN`] of its sign (NaN and finite values
/// unchanged).
#[inline(always)]
fn finite(r: f64) -> f64 {
    if r.is_infinite() {
        INF_STAND_IN.copysign(r)
    } else {
        r
    }
}

/// The AND and the OR of sign codes (branch-free: they vectorise).
fn and_or(codes: &[u8]) -> [u8; 2] {
    [
        codes.iter().fold(0xFF, |m, &x| m & x),
        codes.iter().fold(0, |m, &x| m | x),
    ]
}

/// The sign code of one value (see [`Sample::codes`]).
#[inline(always)]
fn sign_code<T: Sample>(v: T, level: f64) -> u8 {
    let r = v.to_f64() - level;
    (r > 0.0) as u8 | ((!r.is_nan() as u8) << 1)
}

macro_rules! sample {
    ($($t:ty),*) => {$(
        impl Sample for $t {
            #[inline(always)]
            fn to_f64(self) -> f64 {
                self as f64
            }
        }
    )*};
}
sample!(f64, i8, i16, i32, i64, u8, u16, u32, u64);

impl Sample for f32 {
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }

    /// Compares in `f32` (twice the lanes, no conversions): `v > level` exactly when `v` is
    /// above the largest `f32` not above `level`.
    #[inline]
    fn codes(row: &[f32], level: f64, out: &mut [u8], bits: &mut [u64]) -> [u8; 2] {
        let a = f32_threshold(level);
        // Sixteen at a time: the codes `2 * (not NaN) + (above)` formed in 32-bit lanes from
        // the comparison masks, then narrowed to bytes with two packs.
        let n = out.len().min(row.len());
        let whole = n - n % 16;
        let (av, two) = (f32x4::splat(a), i32x4::splat(2));
        let code = |v: &[f32]| -> i32x4 {
            let x = f32x4::from(<[f32; 4]>::try_from(v).expect("4 values"));
            let above: i32x4 = wide::bytemuck::cast(x.simd_gt(av));
            let valid: i32x4 = wide::bytemuck::cast(x.simd_eq(x));
            (valid & two) - above
        };
        let (mut and, mut or) = (u8x16::splat(0xFF), u8x16::splat(0));
        bits.fill(0);
        for (t, (o, v)) in out[..whole]
            .chunks_exact_mut(16)
            .zip(row[..whole].chunks_exact(16))
            .enumerate()
        {
            let c: [i32x4; 4] = std::array::from_fn(|q| code(&v[4 * q..4 * q + 4]));
            let lo = i16x8::from_i32x8_saturate(wide::bytemuck::cast([c[0], c[1]]));
            let hi = i16x8::from_i32x8_saturate(wide::bytemuck::cast([c[2], c[3]]));
            let x = u8x16::narrow_i16x8(lo, hi);
            o.copy_from_slice(&x.to_array());
            (and, or) = (and & x, or | x);
            bits[t / 4] |= bit0s(x) << (16 * (t % 4));
        }
        for (i, (o, &v)) in out[whole..n].iter_mut().zip(&row[whole..n]).enumerate() {
            *o = (v > a) as u8 | ((!v.is_nan() as u8) << 1);
            bits[(whole + i) / 64] |= u64::from(*o & 1) << ((whole + i) % 64);
        }
        let [ta, to] = and_or(&out[whole..n]);
        [
            and.to_array().iter().fold(ta, |m, &x| m & x),
            or.to_array().iter().fold(to, |m, &x| m | x),
        ]
    }

    /// [`Sample::above`] sixteen at a time: four compares narrowed to one byte mask; the NaN
    /// test is a running sum of the values (NaN when one is, or when infinities of both
    /// signs meet: then the row is checked value by value).
    #[inline]
    fn above(row: &[f32], level: f64, bits: &mut [u64]) -> bool {
        let a = f32_threshold(level);
        let av = f32x4::splat(a);
        let mut sum = f32x4::splat(0.0);
        bits.fill(0);
        let whole = row.len() - row.len() % 16;
        for (t, v) in row[..whole].chunks_exact(16).enumerate() {
            let x: [f32x4; 4] = std::array::from_fn(|q| {
                f32x4::from(<[f32; 4]>::try_from(&v[4 * q..4 * q + 4]).expect("4 values"))
            });
            let m: [i32x4; 4] = std::array::from_fn(|q| wide::bytemuck::cast(x[q].simd_gt(av)));
            let lo = i16x8::from_i32x8_saturate(wide::bytemuck::cast([m[0], m[1]]));
            let hi = i16x8::from_i32x8_saturate(wide::bytemuck::cast([m[2], m[3]]));
            let b: u8x16 =
                wide::bytemuck::cast(i8x16::from_i16x16_saturate(wide::bytemuck::cast([lo, hi])));
            bits[t / 4] |= u64::from(b.to_bitmask()) << (16 * (t % 4));
            sum += (x[0] + x[1]) + (x[2] + x[3]);
        }
        let mut valid = !sum.is_nan().any() || row[..whole].iter().all(|v| !v.is_nan());
        for (i, &v) in row.iter().enumerate().skip(whole) {
            bits[i / 64] |= u64::from(v > a) << (i % 64);
            valid &= !v.is_nan();
        }
        valid
    }
}

impl Sample for bool {
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as u8 as f64
    }
}

/// An indexed isosurface mesh.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct IsoMesh {
    /// Vertex coordinates, mapped through the grids.
    pub vertices: Vec<[f32; 3]>,
    /// Unit normals (toward decreasing values), one per vertex.
    pub normals: Vec<[f32; 3]>,
    /// Triangles (0-based indices).
    pub faces: Vec<[u32; 3]>,
}

pub use crate::grid::check_grid;

/// The isosurface `f = level` of the volume `vol` (axis 0 ↔ `grids[0]`, etc.).
///
/// `mask`, when given, must have the volume's shape: only cells whose eight corners are `true`
/// are contoured. A level outside the data's range gives an empty mesh. The mesh is the same
/// whatever the number of threads.
pub fn contour<T: Sample>(
    vol: ArrayView3<'_, T>,
    level: f64,
    grids: [&[f64]; 3],
    mask: Option<ArrayView3<'_, bool>>,
) -> Result<IsoMesh> {
    contour_parts(vol, level, grids, mask).map(Contoured::into_mesh)
}

/// [`contour`], stopping before a small mesh is gathered into one set of arrays: the caller
/// may allocate them (`Contoured::counts`) where it likes (numpy's allocator, which asks for
/// huge pages) and fill them. A large mesh is gathered into its own arrays as it is made.
pub fn contour_parts<T: Sample>(
    vol: ArrayView3<'_, T>,
    level: f64,
    grids: [&[f64]; 3],
    mask: Option<ArrayView3<'_, bool>>,
) -> Result<Contoured> {
    let dims = vol.shape();
    let dims = [dims[0], dims[1], dims[2]];
    check_inputs(dims, level, grids, mask.as_ref(), "the volume's")?;
    if dims.iter().any(|&n| n < 2) {
        return Ok(Contoured::default());
    }
    Ok(Ctx::new(vol, level, grids, mask).0.run())
}

/// Checks a volume's (or a block's: `whose`) grids, mask shape and level.
fn check_inputs(
    dims: [usize; 3],
    level: f64,
    grids: [&[f64]; 3],
    mask: Option<&ArrayView3<'_, bool>>,
    whose: &str,
) -> Result<()> {
    for (a, name) in ["x", "y", "z"].into_iter().enumerate() {
        check_grid(grids[a], dims[a], name)?;
    }
    if let Some(m) = mask {
        if m.shape() != dims {
            return Err(Error::shape(
                "mask",
                format!("expected shape {:?} ({whose}), got {:?}", dims, m.shape()),
            ));
        }
    }
    if level.is_nan() {
        return Err(Error::value("level", "must be a number, got NaN"));
    }
    if level.is_infinite() {
        // (with numpy's comparisons nothing is above +inf and -inf is below itself: no
        // surface a level can cut, and `v - level` would be NaN at the infinite values)
        return Err(Error::value(
            "level",
            format!("must be finite, got {level}"),
        ));
    }
    Ok(())
}

/// The number of vertices of the isosurfaces of `vol` at all the `levels` together: one per
/// grid edge that a level cuts (one end above it, the other not, neither NaN), summed over the
/// levels. That is [`contour`]'s vertex count without a mask (an upper bound with one), found
/// without making any mesh: one binary search per grid point, the volume read once (in
/// parallel over its first axis). NaN levels are ignored.
pub fn count_vertices<T: Sample>(vol: ArrayView3<'_, T>, levels: &[f64]) -> u64 {
    let mut lv: Vec<f64> = levels.iter().copied().filter(|l| !l.is_nan()).collect();
    lv.sort_by(f64::total_cmp);
    let sh = vol.shape();
    let (nx, ny, nz) = (sh[0], sh[1], sh[2]);
    if lv.is_empty() || nx == 0 || ny == 0 || nz == 0 {
        return 0;
    }
    // Levels strictly below `v` (those that `v` is above); None for NaN.
    let below = |v: T| {
        let v = v.to_f64();
        (!v.is_nan()).then(|| lv.partition_point(|&l| l < v) as i64)
    };
    let plane = |i: usize| -> Vec<Option<i64>> {
        let mut out = Vec::with_capacity(ny * nz);
        for j in 0..ny {
            for k in 0..nz {
                out.push(below(vol[[i, j, k]]));
            }
        }
        out
    };
    let cut = |a: Option<i64>, b: Option<i64>| match (a, b) {
        (Some(a), Some(b)) => (a - b).unsigned_abs(),
        _ => 0,
    };
    (0..nx)
        .into_par_iter()
        .map(|i| {
            // a stop asked for (Ctrl-C): the count is discarded by the caller
            if crate::cancel::requested() {
                return 0;
            }
            let p = plane(i);
            let mut n = 0u64;
            for j in 0..ny {
                for k in 0..nz {
                    let c = p[j * nz + k];
                    if k + 1 < nz {
                        n += cut(c, p[j * nz + k + 1]);
                    }
                    if j + 1 < ny {
                        n += cut(c, p[(j + 1) * nz + k]);
                    }
                }
            }
            if i + 1 < nx {
                let q = plane(i + 1);
                n += p.iter().zip(&q).map(|(&a, &b)| cut(a, b)).sum::<u64>();
            }
            n
        })
        .sum()
}

/// A contoured volume: its mesh, or (for a small mesh) the chunk outputs it is made of, which
/// [`Contoured::fill`] gathers into caller-allocated arrays.
pub enum Contoured {
    /// Chunk outputs in order, with the running vertex and face counts before each (one more
    /// entry than chunks).
    Parts {
        /// The outputs.
        outs: Vec<ChunkOut>,
        /// Vertices before each chunk.
        voff: Vec<usize>,
        /// Faces before each chunk.
        foff: Vec<usize>,
    },
    /// The gathered mesh.
    Mesh(IsoMesh),
}

impl Default for Contoured {
    fn default() -> Self {
        Contoured::Mesh(IsoMesh::default())
    }
}

impl Contoured {
    /// Vertices and triangles of the mesh.
    pub fn counts(&self) -> (usize, usize) {
        match self {
            Contoured::Parts { voff, foff, .. } => (
                voff.last().copied().unwrap_or(0),
                foff.last().copied().unwrap_or(0),
            ),
            Contoured::Mesh(m) => (m.vertices.len(), m.faces.len()),
        }
    }

    /// The mesh in arrays of its own.
    pub fn into_mesh(self) -> IsoMesh {
        match self {
            Contoured::Mesh(m) => m,
            parts => {
                let (nv, nf) = parts.counts();
                let mut mesh = IsoMesh {
                    vertices: vec![[0.0; 3]; nv],
                    normals: vec![[0.0; 3]; nv],
                    faces: vec![[0; 3]; nf],
                };
                parts
                    .fill(&mut mesh.vertices, &mut mesh.normals, &mut mesh.faces)
                    .expect("arrays of the counted sizes");
                mesh
            }
        }
    }

    /// Writes the mesh into `vertices`, `normals` and `faces` (of [`Contoured::counts`]'s
    /// sizes), in parallel, and keeps the chunk buffers for the next call.
    pub fn fill(
        self,
        vertices: &mut [[f32; 3]],
        normals: &mut [[f32; 3]],
        faces: &mut [[u32; 3]],
    ) -> Result<()> {
        let (nv, nf) = self.counts();
        if vertices.len() != nv || normals.len() != nv || faces.len() != nf {
            return Err(Error::shape(
                "vertices",
                format!(
                    "expected {nv} vertices, {nv} normals and {nf} faces, got {}, {} and {}",
                    vertices.len(),
                    normals.len(),
                    faces.len()
                ),
            ));
        }
        let (outs, voff, foff) = match self {
            Contoured::Mesh(m) => {
                vertices.copy_from_slice(&m.vertices);
                normals.copy_from_slice(&m.normals);
                faces.copy_from_slice(&m.faces);
                return Ok(());
            }
            Contoured::Parts { outs, voff, foff } => (outs, voff, foff),
        };
        let mut vs = split(vertices, &voff);
        let mut ns = split(normals, &voff);
        let mut fs = split(faces, &foff);
        vs.par_iter_mut()
            .zip(ns.par_iter_mut())
            .zip(fs.par_iter_mut())
            .enumerate()
            .for_each(|(c, ((v, n), f))| {
                let o = &outs[c];
                v.copy_from_slice(&o.verts);
                n.copy_from_slice(&o.norms);
                let remap = Remap::new(voff[c], voff[c + 1]);
                for (d, s) in f.iter_mut().zip(&o.faces) {
                    *d = remap.face(s);
                }
            });
        outs.into_iter().for_each(ChunkOut::recycle);
        Ok(())
    }
}

/// Asks the kernel to back `v`'s allocation with transparent huge pages where it can (as
/// numpy does for its large arrays): writing a mesh of hundreds of megabytes then costs a few
/// hundred page faults instead of a few hundred thousand. Best effort: nothing changes where
/// huge pages are off or the call fails.
fn advise_huge_pages<T>(v: &Vec<T>) {
    #[cfg(target_os = "linux")]
    {
        const PAGE: usize = 4096;
        let bytes = v.capacity() * std::mem::size_of::<T>();
        if bytes < (4 << 20) {
            return;
        }
        // The whole pages of the allocation: with them the mapping that holds a large
        // allocation (its first page starts just before the buffer), so the advice covers
        // that mapping whole and later growth can still move it without copying.
        let start = (v.as_ptr() as usize) & !(PAGE - 1);
        let end = (v.as_ptr() as usize + bytes).next_multiple_of(PAGE);
        #[allow(unsafe_code)]
        // SAFETY: `madvise(MADV_HUGEPAGE)` only tells the kernel how it may back this range
        // of the process's own memory, pages that belong to `v`'s allocation (and its
        // allocator's header on the first one); contents and validity are unchanged, and a
        // failure (an error return) is harmless, so it is ignored.
        unsafe {
            libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_HUGEPAGE);
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

/// A chunk's ids in the mesh: its own vertices follow the `base` before it, and ids marked
/// [`FOREIGN`] are ranks among the next chunk's first vertices (from `next`).
struct Remap {
    base: u32,
    next: u32,
}

impl Remap {
    fn new(base: usize, next: usize) -> Self {
        Remap {
            base: base as u32,
            next: next as u32,
        }
    }
    #[inline(always)]
    fn face(&self, f: &[u32; 3]) -> [u32; 3] {
        f.map(|x| {
            if x & FOREIGN != 0 {
                self.next + (x & !FOREIGN)
            } else {
                self.base + x
            }
        })
    }
}

/// The mesh as it is gathered, chunk by chunk in order (whatever finishes first). While the
/// chunks are small in all they are held as they are (pooled buffers, gathered by the caller
/// into arrays it allocates); once the mesh, projected from the chunks so far, passes
/// [`HOLD_BYTES`], they are appended to the mesh's own arrays as soon as the chunks before
/// them are, so a large mesh is written once and its chunk buffers stay few.
#[derive(Default)]
struct Sink {
    /// Finished chunks waiting for an earlier one.
    waiting: Vec<Option<ChunkOut>>,
    /// The chunks' first slabs, and the number of slabs at the end.
    starts: Vec<usize>,
    /// The next chunk in order.
    next: usize,
    /// Chunks held in order, with the running counts before each (and after the last).
    held: Vec<ChunkOut>,
    voff: Vec<usize>,
    foff: Vec<usize>,
    /// The bytes of the held chunks' contents.
    held_bytes: usize,
    /// The mesh gathered so far, once the projected mesh passes [`HOLD_BYTES`].
    mesh: Option<IsoMesh>,
    /// Chunk buffers already appended to `mesh`, for the workers' next chunks: a call keeps
    /// the few it has in flight however large they are (the global pool keeps at most
    /// [`POOL_BYTES`] between calls), so a large mesh's chunks are written into memory that
    /// is already mapped.
    spare: Vec<ChunkOut>,
}

impl Sink {
    fn new(starts: &[usize]) -> Self {
        Sink {
            waiting: (1..starts.len()).map(|_| None).collect(),
            starts: starts.to_vec(),
            voff: vec![0],
            foff: vec![0],
            ..Sink::default()
        }
    }

    /// Takes chunk `c`'s output and passes on every chunk that is now next in line.
    fn put(&mut self, c: usize, out: ChunkOut) {
        self.waiting[c] = Some(out);
        while let Some(o) = self.waiting.get_mut(self.next).and_then(Option::take) {
            self.next += 1;
            let (v, f) = (
                self.voff[self.voff.len() - 1],
                self.foff[self.foff.len() - 1],
            );
            self.voff.push(v + o.verts.len());
            self.foff.push(f + o.faces.len());
            self.held_bytes += o.len_bytes();
            self.held.push(o);
            // Held bytes projected to all slabs: a large mesh is appended from its first
            // chunk on, so its chunk buffers return to the workers at once.
            let projected = self.held_bytes.max(self.share(self.held_bytes));
            if self.mesh.is_some() || projected > HOLD_BYTES.load(Relaxed) {
                self.append_held();
            }
        }
    }

    /// Appends the held chunks to the mesh.
    fn append_held(&mut self) {
        // a first estimate of the whole, from the slabs made so far (grown as needed)
        let est = |n: usize| self.share(n) * 9 / 8;
        let (ev, ef) = (est(self.voff[self.next]), est(self.foff[self.next]));
        let m = self.mesh.get_or_insert_with(|| {
            // Arrays of an earlier large mesh where there are (see `reuse`).
            IsoMesh {
                vertices: reuse::take(ev),
                normals: reuse::take(ev),
                faces: reuse::take(ef),
            }
        });
        let first = self.next - self.held.len();
        for (x, o) in self.held.drain(..).enumerate() {
            let remap = Remap::new(self.voff[first + x], self.voff[first + x + 1]);
            m.vertices.extend_from_slice(&o.verts);
            m.normals.extend_from_slice(&o.norms);
            m.faces.extend(o.faces.iter().map(|f| remap.face(f)));
            self.spare.push(o.cleared());
        }
        self.held_bytes = 0;
    }

    /// `n`, made by the chunks passed on so far, projected to all slabs.
    fn share(&self, n: usize) -> usize {
        let (done, all) = (self.starts[self.next], self.starts[self.starts.len() - 1]);
        (n as f64 * all as f64 / done.max(1) as f64) as usize
    }

    /// A buffer for the next chunk: a spare one of this call, or one from the pool.
    fn buffer(&mut self) -> ChunkOut {
        self.spare.pop().unwrap_or_else(ChunkOut::pooled)
    }

    fn finish(mut self) -> Contoured {
        self.spare.drain(..).for_each(ChunkOut::recycle);
        if let Some(m) = self.mesh {
            debug_assert!(self.held.is_empty(), "appended as they came");
            return Contoured::Mesh(m);
        }
        if self.held.len() == 1 {
            // one chunk: its arrays are the mesh (no foreign vertices)
            let o = self.held.pop().expect("one chunk");
            return Contoured::Mesh(IsoMesh {
                vertices: o.verts,
                normals: o.norms,
                faces: o.faces,
            });
        }
        Contoured::Parts {
            outs: self.held,
            voff: self.voff,
            foff: self.foff,
        }
    }
}

/// Output axis orders of [`Ctx::emit_in`]: internal axes reversed (a C-order volume), the
/// same (Fortran order), or another permutation.
const REVERSED: u8 = 0;
const SAME: u8 = 1;
const PERMUTED: u8 = 2;

const FOREIGN: u32 = 1 << 31;
const NONE: u32 = u32::MAX;

struct Ctx<'a, T> {
    v: ArrayView3<'a, T>,
    /// The volume's memory and (non-negative) strides, when it is one contiguous block.
    fast: Option<(&'a [T], [usize; 3])>,
    mask: Option<ArrayView3<'a, bool>>,
    g: [&'a [f64]; 3],
    /// `1 / (g[i + 1] - g[i - 1])` per internal axis (0 at the ends): central differences.
    inv2: [Vec<f64>; 3],
    /// Output axis -> internal axis (internal axis `a` is the volume's axis `perm[a]`).
    inv_perm: [usize; 3],
    n: [usize; 3],
    level: f64,
    flip: bool,
    /// With `fast`: the offsets of a cell's eight corners from its origin (corner `c` at
    /// `+ (c & 1, c >> 1 & 1, c >> 2 & 1)`).
    coff: [usize; 8],
    /// Per internal axis, the points `win[a][0]..=win[a][1]` whose cells are contoured: all of
    /// them (`[0, n - 1]`), or a block's cells inside a volume that carries its halo (the
    /// points around them are read for gradients only; see [`block`]).
    win: [[usize; 2]; 3],
    /// A block's place in its volume: its vertices then get global keys (see [`block`]).
    block: Option<block::Walk>,
}

impl<'a, T: Sample> Ctx<'a, T> {
    /// The context of a checked volume of at least two points per axis, all of its cells;
    /// internal axes (i, j, k) are fastest to slowest in memory: internal axis `a` is the
    /// volume's axis `perm[a]` (returned with it).
    fn new(
        vol: ArrayView3<'a, T>,
        level: f64,
        grids: [&'a [f64]; 3],
        mask: Option<ArrayView3<'a, bool>>,
    ) -> (Self, [usize; 3]) {
        let sh = vol.shape();
        let dims = [sh[0], sh[1], sh[2]];
        let st = vol.strides();
        let mut perm = [0usize, 1, 2];
        perm.sort_by_key(|&a| (st[a].unsigned_abs(), a));
        let odd = (perm[0] > perm[1]) as u8 + (perm[0] > perm[2]) as u8 + (perm[1] > perm[2]) as u8;
        let v = vol.permuted_axes(perm);
        let fast = if v.strides().iter().all(|&s| s >= 0) {
            let st = [
                v.strides()[0] as usize,
                v.strides()[1] as usize,
                v.strides()[2] as usize,
            ];
            v.to_slice_memory_order().map(|d| (d, st))
        } else {
            None
        };
        let n = perm.map(|a| dims[a]);
        let ctx = Ctx {
            v,
            fast,
            mask: mask.map(|m| m.permuted_axes(perm)),
            g: perm.map(|a| grids[a]),
            inv2: perm.map(|a| central_reciprocals(grids[a])),
            inv_perm: [0, 1, 2].map(|b| perm.iter().position(|&a| a == b).unwrap_or(b)),
            n,
            level,
            flip: !odd.is_multiple_of(2),
            coff: fast.map_or([0; 8], |(_, st)| {
                std::array::from_fn(|c| {
                    (c & 1) * st[0] + (c >> 1 & 1) * st[1] + (c >> 2 & 1) * st[2]
                })
            }),
            win: n.map(|m| [0, m - 1]),
            block: None,
        };
        (ctx, perm)
    }
}

/// A row of edges of a contiguous volume whose ends lie inside the grid in y and z: the
/// flat index of the row's first point, the offset of an edge's far end, and the
/// central-difference reciprocals in y and z at both ends.
struct FlatRow {
    row0: usize,
    far: usize,
    inv: [[f64; 2]; 2],
}

/// An edge point before its normal is normalised (see [`Ctx::edge_point_raw`]).
#[derive(Clone, Copy, Default)]
struct RawPoint {
    pos: [f64; 3],
    /// The interpolated gradient, negated.
    n: [f64; 3],
    /// Whether the field falls along the edge (the fallback normal's direction).
    falling: bool,
}

impl RawPoint {
    /// The unit normal: `n` normalised, or the edge's direction toward decreasing values
    /// when `n` is zero or not finite.
    #[inline(always)]
    fn normal(&self, axis: usize) -> [f64; 3] {
        let [n0, n1, n2] = self.n;
        let len = (n0 * n0 + n1 * n1 + n2 * n2).sqrt();
        if len > 0.0 && len.is_finite() {
            let inv = 1.0 / len;
            [n0 * inv, n1 * inv, n2 * inv]
        } else {
            let d = if self.falling { 1.0 } else { -1.0 };
            [0, 1, 2].map(|a| if a == axis { d } else { 0.0 })
        }
    }
}

/// One chunk's share of the mesh.
#[derive(Default)]
pub struct ChunkOut {
    verts: Vec<[f32; 3]>,
    norms: Vec<[f32; 3]>,
    /// Triangles; an index with [`FOREIGN`] set is a vertex of the next chunk's first plane
    /// (its rank there: that chunk creates those vertices first, in rank order).
    faces: Vec<[u32; 3]>,
    /// A block's vertices' global keys and [`block::OWNED`] / [`block::SHARED`] flags (empty
    /// elsewhere).
    keys: Vec<u64>,
    flags: Vec<u8>,
}

impl ChunkOut {
    /// The bytes of its contents (what the mesh will hold of it).
    fn len_bytes(&self) -> usize {
        (self.verts.len() + self.norms.len() + self.faces.len()) * 12
    }
    /// The bytes of its buffers.
    fn bytes(&self) -> usize {
        self.verts.capacity() * 12 + self.norms.capacity() * 12 + self.faces.capacity() * 12
    }
    /// A cleared output with capacity from earlier calls: a pooled one, else the arrays of
    /// chunks the pool had no room for, kept a few seconds (see [`reuse`]), else new ones.
    fn pooled() -> ChunkOut {
        if let Some(o) = OUT_POOL.lock().ok().and_then(|mut p| p.pop()) {
            return o;
        }
        ChunkOut {
            verts: reuse::take_kept(KEPT_CHUNK_BYTES).unwrap_or_default(),
            norms: reuse::take_kept(KEPT_CHUNK_BYTES).unwrap_or_default(),
            faces: reuse::take_kept(KEPT_CHUNK_BYTES).unwrap_or_default(),
            ..ChunkOut::default()
        }
    }
    /// Returns a cleared output to the pool, or, past [`POOL_BYTES`], its arrays to
    /// [`reuse`]'s shelves (a large mesh's call has more chunk buffers in flight than the
    /// pool keeps).
    fn recycle(o: ChunkOut) {
        let o = o.cleared();
        if let Ok(mut pool) = OUT_POOL.lock() {
            let total: usize = pool.iter().map(ChunkOut::bytes).sum();
            if total + o.bytes() <= POOL_BYTES {
                pool.push(o);
                return;
            }
        }
        reuse::give(o.verts);
        reuse::give(o.norms);
        reuse::give(o.faces);
    }

    /// `self` emptied, with its capacity.
    fn cleared(mut self) -> ChunkOut {
        self.verts.clear();
        self.norms.clear();
        self.faces.clear();
        self.keys.clear();
        self.flags.clear();
        self
    }
}

/// Chunk outputs kept between calls with their capacity, so that repeated contouring (a
/// level slider, one level after another) writes into memory that is already mapped instead
/// of page-faulting its way through fresh allocations, and chunks grow without copies.
static OUT_POOL: std::sync::Mutex<Vec<ChunkOut>> = std::sync::Mutex::new(Vec::new());
/// The most memory [`OUT_POOL`] keeps.
const POOL_BYTES: usize = 96 << 20;
/// The largest kept array a chunk takes (a chunk is about a twelfth of the slabs or less).
const KEPT_CHUNK_BYTES: usize = 64 << 20;
/// A mesh projected (from its chunks so far) past this many bytes is gathered as it is made,
/// into arrays that [`reuse`] can keep. Measured through `contour3d` (15 calls, 256³): the
/// gyroid's median 57-70 ms with 96 MiB here, 52-57 ms with 4 MiB; the sphere 29-33 ms and
/// 25-29 ms (no page faults, no gathering pass after the chunks); below 4 MiB, holding is
/// as fast or faster (nmix3, 3 MB: 11-14 ms either way, 15-17 ms appended at 1 MiB).
static HOLD_BYTES: AtomicUsize = AtomicUsize::new(4 << 20);

/// Sets the projected mesh size past which the mesh is gathered as it is made (default
/// 4 MiB; for tests: both ways give the same mesh) and returns the previous one.
#[doc(hidden)]
pub fn set_hold_limit(bytes: usize) -> usize {
    HOLD_BYTES.swap(bytes, Relaxed)
}

/// The edges of one family (the x or y edges of a plane, or the z edges of a slab) that carry
/// a vertex: a bitmap, row by row. The owner creates their vertices in row-major order, so an
/// edge's id is `base + rank` (its rank among the marked edges), and records each id by
/// position in [`Scratch::vid`] for the cells. Debug builds also keep the running counts, to
/// check the cells' ids against the ranks.
#[derive(Default)]
struct EdgeIds {
    bits: Vec<u64>,
    /// Marked edges before each word (debug builds).
    before: Vec<u32>,
    /// Marked edges in all (debug builds).
    count: u32,
}

impl EdgeIds {
    #[inline(always)]
    fn rank(&self, w: usize, b: usize) -> u32 {
        self.before[w] + (self.bits[w] & ((1u64 << b) - 1)).count_ones()
    }
    /// Sets the running counts from the bits (debug builds: release builds need no ranks).
    fn finish(&mut self) {
        if !cfg!(debug_assertions) {
            return;
        }
        self.before.clear();
        let mut n = 0u32;
        for &w in &self.bits {
            self.before.push(n);
            // (Most words are empty; `count_ones` is a dozen instructions without POPCNT.)
            if w != 0 {
                n += w.count_ones();
            }
        }
        self.count = n;
    }
}

/// The ids of a plane's x and y edge vertices.
#[derive(Default)]
struct PlaneIds {
    x: EdgeIds,
    y: EdgeIds,
    /// The chunk-local id of the first x vertex (y vertices follow the x ones), or `FOREIGN`
    /// when the plane belongs to the next chunk (ids are then `FOREIGN | rank`).
    base: u32,
}

/// The marked edges of a slab, in five families: the x and y edges of its lower plane, those
/// of its upper plane, and its z edges. A marked edge's id is `start[f]` plus its rank in its
/// family (`start` is `FOREIGN | …` for a plane of the next chunk; debug builds, which check
/// [`Scratch::vid`] with it).
struct SlabIds<'a> {
    fam: [&'a EdgeIds; 5],
    start: [u32; 5],
    /// Words per row of an [`EdgeIds`].
    wpr: usize,
}

/// Per cell edge: its family in [`SlabIds`] and the offsets of its origin from the cell's in
/// x and y, from [`edge_origin`].
const EDGE_FAM: [(u8, u8, u8); 12] = {
    let mut t = [(0, 0, 0); 12];
    let mut e = 0;
    while e < 12 {
        let (axis, q) = edge_origin(e, [0, 0, 0]);
        // x and y edges of the lower (q[2] == 0) or upper plane, or the slab's z edges.
        let f = if axis == 2 { 4 } else { axis + 2 * q[2] };
        t[e] = (f as u8, q[0] as u8, q[1] as u8);
        e += 1;
    }
    t
};

impl<'a> SlabIds<'a> {
    fn new(sc: &'a Scratch, k: usize, wpr: usize) -> Self {
        let (lo, hi) = (&sc.planes[k & 1], &sc.planes[(k + 1) & 1]);
        // FOREIGN + r == FOREIGN | r: ranks stay below 2^31.
        let y0 = |pl: &PlaneIds| pl.base + pl.x.count;
        SlabIds {
            fam: [&lo.x, &lo.y, &hi.x, &hi.y, &sc.z],
            start: [lo.base, y0(lo), hi.base, y0(hi), sc.z_base],
            wpr,
        }
    }

    /// The id of cell edge `e` of the cell at `(i, j)`, from the ranks (debug builds).
    #[inline(always)]
    fn id(&self, e: usize, i: usize, j: usize) -> u32 {
        let (f, di, dj) = EDGE_FAM[e];
        let (x, y) = (i + di as usize, j + dj as usize);
        let (w, b) = (y * self.wpr + x / 64, x % 64);
        let fam = self.fam[f as usize];
        debug_assert!(fam.bits[w] >> b & 1 == 1, "unmarked edge {e} at ({i}, {j})");
        self.start[f as usize] + fam.rank(w, b)
    }
}

/// The x and y edges' id planes of plane `kk` in [`Scratch::vid`].
fn vid_planes(vid: &mut [u32], n: [usize; 3], kk: usize) -> [&mut [u32]; 2] {
    let plane = n[0] * n[1];
    let at = 2 * (kk & 1) * plane;
    let (x, y) = vid[at..at + 2 * plane].split_at_mut(plane);
    [x, y]
}

/// Per-worker scratch, reused across chunks.
struct Scratch {
    /// Sign codes of three planes (slot = plane % 3: the slab's two and the next one, read
    /// ahead so that the gradients' reads of plane k + 2 find it in cache).
    signs: [Vec<u8>; 3],
    /// Whether the plane in that slot has its codes in `signs` (planes valid throughout get
    /// only their bits in `above`, until a plane beside them needs codes).
    coded: [bool; 3],
    /// The same planes' above-the-level bits, `ni.div_ceil(64)` words per row (bits past the
    /// row's end clear): where a plane is valid throughout, its edges are marked from these,
    /// 64 at a time.
    above: [Vec<u64>; 3],
    uni: [Vec<u8>; 3],
    /// Whether every point of the plane in that slot is valid (no NaN, not masked).
    valid: [bool; 3],
    /// Vertex ids of the x/y edges of the slab's two planes (slot = plane parity).
    planes: [PlaneIds; 2],
    /// Vertex ids of the slab's z edges.
    z: EdgeIds,
    z_base: u32,
    /// The cells of a row that have a marked edge (a bit per cell).
    act: Vec<u64>,
    /// The 8-bit corner codes of a row of points of the four rows around a row of cells
    /// (two bits per row: sign and validity).
    qrow: Vec<u8>,
    /// The vertex ids of marked edges by position (entries of other edges are stale), five
    /// planes of `ni * nj`: the x then y edges of the planes of each parity, then the slab's
    /// z edges (see [`vid_planes`]).
    vid: Vec<u32>,
    faces_per_slab: usize,
    /// The plane size it was made for.
    dims: (usize, usize),
}

/// Scratch of earlier calls, for later ones on planes of the same size (making it anew per
/// call faulted its pages in again: 2 % of a 256³ sphere's time), at most
/// [`SCRATCH_POOL_BYTES`] in all.
static SCRATCH_POOL: std::sync::Mutex<Vec<Scratch>> = std::sync::Mutex::new(Vec::new());
const SCRATCH_POOL_BYTES: usize = 16 << 20;

impl Scratch {
    /// A scratch for planes of `ni` by `nj` points: a kept one, else a new one.
    fn pooled(ni: usize, nj: usize) -> Self {
        let kept = SCRATCH_POOL.lock().ok().and_then(|mut pool| {
            let at = pool.iter().position(|sc| sc.dims == (ni, nj))?;
            Some(pool.swap_remove(at))
        });
        match kept {
            Some(mut sc) => {
                sc.faces_per_slab = 0;
                sc
            }
            None => Scratch::new(ni, nj),
        }
    }

    /// Keeps it for a later call, dropping the oldest kept ones past the budget.
    fn recycle(self) {
        let bytes = self.bytes();
        if bytes > SCRATCH_POOL_BYTES {
            return;
        }
        if let Ok(mut pool) = SCRATCH_POOL.lock() {
            let mut total = bytes + pool.iter().map(Scratch::bytes).sum::<usize>();
            while total > SCRATCH_POOL_BYTES && !pool.is_empty() {
                total -= pool.remove(0).bytes();
            }
            pool.push(self);
        }
    }

    /// The bytes of its buffers.
    fn bytes(&self) -> usize {
        let ids = |e: &EdgeIds| e.bits.capacity() * 8 + e.before.capacity() * 4;
        let planes: usize = self.planes.iter().map(|p| ids(&p.x) + ids(&p.y)).sum();
        let rows = |v: &[Vec<u8>; 3]| v.iter().map(Vec::capacity).sum::<usize>();
        rows(&self.signs)
            + rows(&self.uni)
            + self.above.iter().map(|a| a.capacity() * 8).sum::<usize>()
            + planes
            + ids(&self.z)
            + self.act.capacity() * 8
            + self.qrow.capacity()
            + self.vid.capacity() * 4
    }

    fn new(ni: usize, nj: usize) -> Self {
        let p = ni * nj;
        Scratch {
            signs: [vec![0; p], vec![0; p], vec![0; p]],
            coded: [false; 3],
            above: std::array::from_fn(|_| vec![0; ni.div_ceil(64) * nj]),
            uni: [vec![0; nj], vec![0; nj], vec![0; nj]],
            valid: [true; 3],
            planes: [PlaneIds::default(), PlaneIds::default()],
            z: EdgeIds::default(),
            z_base: 0,
            act: vec![],
            qrow: vec![0; ni],
            vid: vec![0; 5 * p],
            faces_per_slab: 0,
            dims: (ni, nj),
        }
    }
}

/// Whether the cell at `(i, j)` of the slab between sign planes `lo` and `hi` (rows of `ni`
/// codes) has eight valid corners.
#[inline]
fn cell_valid(lo: &[u8], hi: &[u8], ni: usize, i: usize, j: usize) -> bool {
    let at = |s: &[u8], ii: usize, jj: usize| s[jj * ni + ii] & 2 != 0;
    [lo, hi]
        .iter()
        .all(|s| at(s, i, j) && at(s, i + 1, j) && at(s, i, j + 1) && at(s, i + 1, j + 1))
}

/// Bit 0 of each of sixteen sign codes, as the low 16 bits.
#[inline(always)]
fn bit0s(codes: u8x16) -> u64 {
    let one = u8x16::splat(1);
    u64::from((codes & one).simd_eq(one).to_bitmask())
}

/// The bits of the last word of a row of `len` bits (64 per word) that the row uses.
fn last_word_mask(len: usize) -> u64 {
    u64::MAX >> (63 - (len - 1) % 64)
}

/// Sets `bits` (a row's words) to the above-the-level bits of a row of sign codes (bit 0 of
/// each), clearing the bits past its end.
fn pack_above(codes: &[u8], bits: &mut [u64]) {
    for (word, c64) in bits.iter_mut().zip(codes.chunks(64)) {
        let mut w = 0u64;
        let whole = c64.chunks_exact(16);
        let rest = whole.remainder();
        for (t, c) in whole.enumerate() {
            w |= bit0s(u8x16::from(<[u8; 16]>::try_from(c).expect("16 codes"))) << (16 * t);
        }
        let base = c64.len() - rest.len();
        for (t, &c) in rest.iter().enumerate() {
            w |= u64::from(c & 1) << (base + t);
        }
        *word = w;
    }
}

/// The codes of a row of valid points (`2 |` its bit) from its above-the-level bits.
fn codes_from_bits(codes: &mut [u8], bits: &[u64]) {
    for (i, c) in codes.iter_mut().enumerate() {
        *c = 2 | (bits[i / 64] >> (i % 64) & 1) as u8;
    }
}

/// Marks, row by row, the edges between points of opposite sign of a plane valid throughout,
/// from above-the-level bits: the edges from the points of row `j` of `a` to those of row `j`
/// of `b` (y edges: `b` is `a` a row on; z edges: the next plane), or with `shift` to the
/// next point of the same row (x edges). `cols` edges per row.
fn mark_bits(
    ids: &mut EdgeIds,
    a: &[u64],
    b: &[u64],
    wpr: usize,
    rows: usize,
    cols: usize,
    shift: bool,
) {
    // (every word of the rows is written below)
    ids.bits.resize(wpr * rows.max(1), 0);
    if rows == 0 {
        ids.bits.fill(0);
    }
    // the row's last word of edges (the bits past the points' end are clear)
    let (last, tail) = ((cols - 1) / 64, last_word_mask(cols));
    for ((out, ra), rb) in ids
        .bits
        .chunks_exact_mut(wpr)
        .zip(a.chunks_exact(wpr))
        .zip(b.chunks_exact(wpr))
        .take(rows)
    {
        if shift {
            let mut next = 0;
            for (o, &x) in out.iter_mut().zip(ra).rev() {
                *o = x ^ ((x >> 1) | (next << 63));
                next = x;
            }
        } else {
            for ((o, &x), &y) in out.iter_mut().zip(ra).zip(rb) {
                *o = x ^ y;
            }
        }
        out[last] &= tail;
        out[last + 1..].iter_mut().for_each(|o| *o = 0);
    }
    ids.finish();
}

/// Unmarks the edges of `ids` (`wpr` words per row) outside `rows` and, in those, outside
/// `cols` (a block's window), and sets the running counts again.
fn clip(ids: &mut EdgeIds, wpr: usize, rows: std::ops::Range<usize>, cols: std::ops::Range<usize>) {
    // the columns' bits in word `wx`
    let word = |wx: usize| {
        let (lo, hi) = (64 * wx, 64 * wx + 64);
        let (a, b) = (cols.start.clamp(lo, hi) - lo, cols.end.clamp(lo, hi) - lo);
        if a >= b {
            0
        } else {
            (u64::MAX >> (64 - (b - a))) << a
        }
    };
    let masks: Vec<u64> = (0..wpr).map(word).collect();
    for (r, row) in ids.bits.chunks_exact_mut(wpr).enumerate() {
        if rows.contains(&r) {
            row.iter_mut().zip(&masks).for_each(|(w, m)| *w &= m);
        } else {
            row.fill(0);
        }
    }
    ids.finish();
}

/// Marks, row by row, the edges from point `(i, j)` of plane `a` to the point `off` codes
/// further in plane `b` (x edges: `a == b`, `off == 1`; y edges: `off == ni`; z edges: the
/// next plane, `off == 0`) whose ends are valid and on opposite sides of the level, where a
/// plane near has invalid points (planes valid throughout: [`mark_bits`]). Rows with
/// `uniform(j)` have none. `used(i, j)` says whether a valid cell touches the edge: edges that
/// no cell contours carry no vertex.
#[allow(clippy::too_many_arguments)]
fn mark_edges(
    ids: &mut EdgeIds,
    a: &[u8],
    b: &[u8],
    ni: usize,
    rows: usize,
    cols: usize,
    off: usize,
    uniform: impl Fn(usize) -> bool,
    used: impl Fn(usize, usize) -> bool,
) {
    // Per byte of 16 edges' end codes: bit 0 differs and bit 1 (valid) set in both.
    let (one, two, three) = (u8x16::splat(1), u8x16::splat(2), u8x16::splat(3));
    let crossing = |x: u8x16, y: u8x16| {
        u64::from(
            (((x ^ y) & one) | (x & y & two))
                .simd_eq(three)
                .to_bitmask(),
        )
    };
    let wpr = ni.div_ceil(64);
    ids.bits.clear();
    ids.bits.resize(wpr * rows.max(1), 0);
    for j in 0..rows {
        if uniform(j) {
            continue;
        }
        let (ra, rb) = (
            &a[j * ni..j * ni + cols],
            &b[j * ni + off..j * ni + off + cols],
        );
        let words = &mut ids.bits[j * wpr..(j + 1) * wpr];
        for (word, (ca, cb)) in words.iter_mut().zip(ra.chunks(64).zip(rb.chunks(64))) {
            let mut w = 0u64;
            let (xa, ya) = (ca.chunks_exact(16), cb.chunks_exact(16));
            let (rest_a, rest_b) = (xa.remainder(), ya.remainder());
            for (t, (x16, y16)) in xa.zip(ya).enumerate() {
                let x = u8x16::from(<[u8; 16]>::try_from(x16).expect("16 bytes"));
                let y = u8x16::from(<[u8; 16]>::try_from(y16).expect("16 bytes"));
                w |= crossing(x, y) << (16 * t);
            }
            if !rest_a.is_empty() {
                // The last (< 16) edges of the row, zero-padded (zeros mark no edge).
                let pad = |r: &[u8]| {
                    let mut p = [0u8; 16];
                    p[..r.len()].copy_from_slice(r);
                    u8x16::from(p)
                };
                w |= crossing(pad(rest_a), pad(rest_b)) << (ca.len() - rest_a.len());
            }
            *word = w;
        }
        for (wi, word) in words.iter_mut().enumerate() {
            let mut rest = *word;
            while rest != 0 {
                let t = rest.trailing_zeros() as usize;
                rest &= rest - 1;
                if !used(wi * 64 + t, j) {
                    *word &= !(1u64 << t);
                }
            }
        }
    }
    ids.finish();
}

impl<T: Sample> Ctx<'_, T> {
    #[inline(always)]
    fn r(&self, p: [usize; 3]) -> f64 {
        match self.fast {
            Some((d, st)) => d[p[0] * st[0] + p[1] * st[1] + p[2] * st[2]].to_f64() - self.level,
            None => self.v[p].to_f64() - self.level,
        }
    }

    /// The values (less the level) at the eight corners of the cell at `p`.
    #[inline(always)]
    fn corners(&self, p: [usize; 3]) -> [f64; 8] {
        match self.fast {
            Some((d, st)) => {
                let b = p[0] * st[0] + p[1] * st[1] + p[2] * st[2];
                let c = &d[b..=b + self.coff[7]];
                self.coff.map(|o| finite(c[o].to_f64() - self.level))
            }
            None => std::array::from_fn(|c| {
                finite(self.r([p[0] + (c & 1), p[1] + (c >> 1 & 1), p[2] + (c >> 2 & 1)]))
            }),
        }
    }

    /// The field's gradient at grid point `p`: central differences inside the grid, one-sided
    /// (or 0) at the walls and next to NaNs.
    #[inline(always)]
    fn grad(&self, p: [usize; 3]) -> [f64; 3] {
        let inside = p[0] > 0
            && p[0] + 1 < self.n[0]
            && p[1] > 0
            && p[1] + 1 < self.n[1]
            && p[2] > 0
            && p[2] + 1 < self.n[2];
        // Fast path: central differences inside a contiguous volume, read straight from
        // memory (the same arithmetic as `grad_slow`'s central differences, so the same bits).
        if let (true, Some((d, st))) = (inside, self.fast) {
            let b = p[0] * st[0] + p[1] * st[1] + p[2] * st[2];
            let c = |a: usize| (d[b + st[a]].to_f64() - d[b - st[a]].to_f64()) * self.inv2[a][p[a]];
            let (gx, gy, gz) = (c(0), c(1), c(2));
            if gx.is_finite() && gy.is_finite() && gz.is_finite() {
                return [gx, gy, gz];
            }
        }
        self.grad_slow(p, inside)
    }

    #[inline(never)]
    fn grad_slow(&self, p: [usize; 3], inside: bool) -> [f64; 3] {
        let mut g = [0.0; 3];
        if inside {
            let raw = |q: [usize; 3]| match self.fast {
                Some((d, st)) => d[q[0] * st[0] + q[1] * st[1] + q[2] * st[2]].to_f64(),
                None => self.v[q].to_f64(),
            };
            for (a, ga) in g.iter_mut().enumerate() {
                let (mut lo, mut hi) = (p, p);
                lo[a] -= 1;
                hi[a] += 1;
                *ga = (raw(hi) - raw(lo)) * self.inv2[a][p[a]];
            }
            if g.iter().all(|v| v.is_finite()) {
                return g;
            }
        }
        match self.fast {
            Some((d, st)) => {
                let b = p[0] * st[0] + p[1] * st[1] + p[2] * st[2];
                // (the same values as `self.r`, from flat indices)
                let at = |a: usize, q: usize| {
                    let f = b + q * st[a] - p[a] * st[a];
                    d[f].to_f64() - self.level
                };
                self.one_sided(p, &mut g, at);
            }
            None => self.one_sided(p, &mut g, |a, q| {
                let mut pp = p;
                pp[a] = q;
                self.r(pp)
            }),
        }
        g
    }

    /// Per axis, the first finite of the central, forward and backward differences at `p`
    /// (each computed only when the one before it is missing or not finite), else 0; `at(a,
    /// q)` is the value (less the level) at `p` moved to `q` along axis `a`.
    #[inline(always)]
    fn one_sided(&self, p: [usize; 3], g: &mut [f64; 3], at: impl Fn(usize, usize) -> f64) {
        for (a, ga) in g.iter_mut().enumerate() {
            let (n, x, c) = (self.n[a], self.g[a], p[a]);
            let diff = |hi: usize, lo: usize| (at(a, hi) - at(a, lo)) / (x[hi] - x[lo]);
            let finite = |v: &f64| v.is_finite();
            *ga = (c > 0 && c + 1 < n)
                .then(|| diff(c + 1, c - 1))
                .filter(finite)
                .or_else(|| (c + 1 < n).then(|| diff(c + 1, c)).filter(finite))
                .or_else(|| (c > 0).then(|| diff(c, c - 1)).filter(finite))
                .unwrap_or(0.0);
        }
    }

    /// Position and unit normal of the point on the edge from `p` along `axis`, in the
    /// internal axis order (kept in registers: no permuted stores in the hot path).
    #[inline(always)]
    fn edge_point(&self, axis: usize, p: [usize; 3]) -> ([f64; 3], [f64; 3]) {
        let raw = self.edge_point_at(axis, p);
        (raw.pos, raw.normal(axis))
    }

    /// [`Ctx::edge_point`] before its normal is normalised, from the grid (any layout, any
    /// point).
    #[inline(always)]
    fn edge_point_at(&self, axis: usize, p: [usize; 3]) -> RawPoint {
        let mut q = p;
        q[axis] += 1;
        let (g0, g1) = (self.grad(p), self.grad(q));
        let (r0, r1) = (self.r(p), self.r(q));
        self.edge_point_raw(axis, p, [g0, g1], [r0, r1])
    }

    /// The position of the edge point and its interpolated, not yet normalised, normal, from
    /// the gradients and the values (less the level) at the ends.
    #[inline(always)]
    fn edge_point_raw(
        &self,
        axis: usize,
        p: [usize; 3],
        [g0, g1]: [[f64; 3]; 2],
        [r0, r1]: [f64; 2],
    ) -> RawPoint {
        let mut s = r0 / (r0 - r1);
        if !(r0.is_finite() && r1.is_finite()) {
            // An infinite end (never NaN: the cells beside NaN are skipped): the limit of the
            // interpolation, the vertex at the finite end; between -inf and +inf, the middle.
            s = match (r0.is_finite(), r1.is_finite()) {
                (true, false) => 0.0,
                (false, true) => 1.0,
                _ => 0.5,
            };
        }
        let at = |a: usize| {
            let x = self.g[a];
            if a == axis {
                x[p[a]] + s * (x[p[a] + 1] - x[p[a]])
            } else {
                x[p[a]]
            }
        };
        let n = |a: usize| -(g0[a] + s * (g1[a] - g0[a]));
        RawPoint {
            pos: [at(0), at(1), at(2)],
            n: [n(0), n(1), n(2)],
            falling: r0 > r1,
        }
    }

    /// An internal-order vector in the output axis order, as `f32`.
    #[inline(always)]
    fn out(&self, v: [f64; 3]) -> [f32; 3] {
        let inv = self.inv_perm;
        [v[inv[0]] as f32, v[inv[1]] as f32, v[inv[2]] as f32]
    }

    /// [`Ctx::out`] for the output axis order `ORDER` (see [`Ctx::emit_in`]).
    #[inline(always)]
    fn out_in<const ORDER: u8>(&self, v: [f64; 3]) -> [f32; 3] {
        match ORDER {
            REVERSED => [v[2] as f32, v[1] as f32, v[0] as f32],
            SAME => [v[0] as f32, v[1] as f32, v[2] as f32],
            _ => self.out(v),
        }
    }

    /// The sign codes of plane `k` (bit 0: above the level, bit 1: valid) and per row its
    /// uniform code (4: mixed); returns whether every point is valid.
    fn sign_plane(&self, k: usize, sc: &mut Scratch, sl: usize) -> bool {
        let (ni, nj) = (self.n[0], self.n[1]);
        let start = self.sign_bits(k, sc, sl);
        sc.coded[sl] = start < nj;
        if start == nj {
            return true;
        }
        let wpr = ni.div_ceil(64);
        let (out, uni, above) = (&mut sc.signs[sl], &mut sc.uni[sl], &mut sc.above[sl]);
        // The rows the bits pass made (valid throughout) get their codes from their bits; the
        // codes pass goes on from the first row it could not make, without reading those again.
        for (codes, bits) in out
            .chunks_exact_mut(ni)
            .zip(above.chunks_exact(wpr))
            .take(start)
        {
            codes_from_bits(codes, bits);
        }
        let lev = self.level;
        let mut valid = true;
        for j in start..nj {
            let o = &mut out[j * ni..(j + 1) * ni];
            let bits = &mut above[j * wpr..(j + 1) * wpr];
            let mut folds = match self.fast {
                // a contiguous row of one block: no per-row view
                Some((d, st)) if st[0] == 1 => {
                    let at = j * st[1] + k * st[2];
                    T::codes(&d[at..at + ni], lev, o, bits)
                }
                _ => {
                    let row = self.v.slice(s![.., j, k]);
                    match row.as_slice() {
                        Some(sl) => T::codes(sl, lev, o, bits),
                        None => {
                            o.iter_mut()
                                .zip(row.iter())
                                .for_each(|(o, &v)| *o = sign_code(v, lev));
                            pack_above(o, bits);
                            and_or(o)
                        }
                    }
                }
            };
            if let Some(m) = &self.mask {
                for (o, &b) in o.iter_mut().zip(m.slice(s![.., j, k]).iter()) {
                    if !b {
                        *o = 0;
                    }
                }
                folds = and_or(o);
            }
            // All codes equal iff AND == OR.
            let [and, or] = folds;
            uni[j] = if and == or { and } else { 4 };
            valid &= and & 2 != 0;
        }
        valid
    }

    /// The above-the-level bits of plane `k` alone and its rows' uniform codes, row by row,
    /// for an unmasked volume with contiguous rows; returns the first row it could not make
    /// (one with a NaN, or not contiguous; `nj`: it made them all, and the plane is valid
    /// throughout), from which [`Ctx::sign_plane`] makes the codes.
    fn sign_bits(&self, k: usize, sc: &mut Scratch, sl: usize) -> usize {
        let (ni, nj) = (self.n[0], self.n[1]);
        let wpr = ni.div_ceil(64);
        if self.mask.is_some() {
            return 0;
        }
        // the bits of a row's last word that are points
        let tail = last_word_mask(ni);
        let (uni, above) = (&mut sc.uni[sl], &mut sc.above[sl]);
        for j in 0..nj {
            let bits = &mut above[j * wpr..(j + 1) * wpr];
            let valid = match self.fast {
                Some((d, st)) if st[0] == 1 => {
                    let at = j * st[1] + k * st[2];
                    T::above(&d[at..at + ni], self.level, bits)
                }
                _ => match self.v.slice(s![.., j, k]).as_slice() {
                    Some(row) => T::above(row, self.level, bits),
                    None => return j,
                },
            };
            if !valid {
                return j;
            }
            // (the codes' AND equals their OR: 2 all below, 3 all above)
            let (last, rest) = bits.split_last().expect("a word per row");
            uni[j] = if *last == 0 && rest.iter().all(|&w| w == 0) {
                2
            } else if *last == tail && rest.iter().all(|&w| w == u64::MAX) {
                3
            } else {
                4
            };
        }
        nj
    }

    /// Makes the byte codes of a plane that [`Ctx::sign_bits`] made as bits (all valid).
    fn ensure_coded(&self, sc: &mut Scratch, kk: usize) {
        let sl = kk % 3;
        if sc.coded[sl] {
            return;
        }
        let (ni, wpr) = (self.n[0], self.n[0].div_ceil(64));
        for (codes, bits) in sc.signs[sl]
            .chunks_exact_mut(ni)
            .zip(sc.above[sl].chunks_exact(wpr))
        {
            codes_from_bits(codes, bits);
        }
        sc.coded[sl] = true;
    }

    /// Marks the x and y edges of plane `kk` that carry a vertex (its sign codes and those of
    /// the planes around it are in `sc.signs`).
    fn mark_plane(&self, sc: &mut Scratch, kk: usize) {
        let [ni, nj, _] = self.n;
        let [wi, wj, wk] = self.win;
        // (the planes of the slabs contoured beside this one)
        let near = kk.saturating_sub(1).max(wk[0])..(kk + 2).min(wk[1] + 1);
        if near.clone().all(|q| sc.valid[q % 3]) {
            let (pl, bits) = (&mut sc.planes[kk & 1], &sc.above[kk % 3]);
            let wpr = ni.div_ceil(64);
            mark_bits(&mut pl.x, bits, bits, wpr, nj, ni - 1, true);
            mark_bits(&mut pl.y, bits, &bits[wpr..], wpr, nj - 1, ni, false);
            self.clip_plane(pl);
            return;
        }
        near.clone().for_each(|q| self.ensure_coded(sc, q));
        let signs = &sc.signs;
        let plane = &signs[kk % 3];
        // Cells (i, j, k') of the slabs beside the plane.
        let slabs = kk.saturating_sub(1).max(wk[0])..kk.min(wk[1] - 1) + 1;
        let cell = |i: usize, j: usize| {
            slabs
                .clone()
                .any(|k| cell_valid(&signs[k % 3], &signs[(k + 1) % 3], ni, i, j))
        };
        let uni = &sc.uni[kk % 3];
        let pl = &mut sc.planes[kk & 1];
        let x_used = |i: usize, j: usize| {
            (j.saturating_sub(1).max(wj[0])..j.min(wj[1] - 1) + 1).any(|jj| cell(i, jj))
        };
        let x_uni = |j: usize| uni[j] != 4;
        mark_edges(&mut pl.x, plane, plane, ni, nj, ni - 1, 1, x_uni, x_used);
        let y_used = |i: usize, j: usize| {
            (i.saturating_sub(1).max(wi[0])..i.min(wi[1] - 1) + 1).any(|ii| cell(ii, j))
        };
        let y_uni = |j: usize| uni[j] != 4 && uni[j] == uni[j + 1];
        mark_edges(&mut pl.y, plane, plane, ni, nj - 1, ni, ni, y_uni, y_used);
        self.clip_plane(pl);
    }

    /// In a block, unmarks a plane's x and y edges outside its window of cells (the halo's).
    #[inline]
    fn clip_plane(&self, pl: &mut PlaneIds) {
        if self.block.is_some() {
            let [wi, wj, _] = self.win;
            let wpr = self.n[0].div_ceil(64);
            clip(&mut pl.x, wpr, wj[0]..wj[1] + 1, wi[0]..wi[1]);
            clip(&mut pl.y, wpr, wj[0]..wj[1], wi[0]..wi[1] + 1);
        }
    }

    /// Marks the z edges of slab `k` that carry a vertex.
    fn mark_z(&self, sc: &mut Scratch, k: usize) {
        let [ni, nj, _] = self.n;
        let all_valid = sc.valid[k % 3] && sc.valid[(k + 1) % 3];
        let [wi, wj, _] = self.win;
        let clip_z = |z: &mut EdgeIds| {
            if self.block.is_some() {
                clip(z, ni.div_ceil(64), wj[0]..wj[1] + 1, wi[0]..wi[1] + 1);
            }
        };
        if all_valid {
            let (a, b) = (&sc.above[k % 3], &sc.above[(k + 1) % 3]);
            mark_bits(&mut sc.z, a, b, ni.div_ceil(64), nj, ni, false);
            clip_z(&mut sc.z);
            return;
        }
        self.ensure_coded(sc, k);
        self.ensure_coded(sc, k + 1);
        let (lo, hi) = (&sc.signs[k % 3], &sc.signs[(k + 1) % 3]);
        let used = |i: usize, j: usize| {
            (j.saturating_sub(1).max(wj[0])..j.min(wj[1] - 1) + 1).any(|jj| {
                (i.saturating_sub(1).max(wi[0])..i.min(wi[1] - 1) + 1)
                    .any(|ii| cell_valid(lo, hi, ni, ii, jj))
            })
        };
        let (ulo, uhi) = (&sc.uni[k % 3], &sc.uni[(k + 1) % 3]);
        let uniform = |j: usize| ulo[j] != 4 && ulo[j] == uhi[j];
        mark_edges(&mut sc.z, lo, hi, ni, nj, ni, 0, uniform, used);
        clip_z(&mut sc.z);
    }

    /// Creates the vertices of the marked edges of one family (`axis`, from plane `k`), in
    /// rank order.
    /// (Generic in the axis, so that each family's copy has its offsets and branches folded.)
    fn emit<const AXIS: usize>(
        &self,
        ids: &EdgeIds,
        vid: &mut [u32],
        out: &mut ChunkOut,
        k: usize,
    ) {
        match self.inv_perm {
            [2, 1, 0] => self.emit_in::<AXIS, REVERSED>(ids, vid, out, k),
            [0, 1, 2] => self.emit_in::<AXIS, SAME>(ids, vid, out, k),
            _ => self.emit_in::<AXIS, PERMUTED>(ids, vid, out, k),
        }
    }

    /// [`Ctx::emit`] for one output axis order (`ORDER`: [`REVERSED`], C order; [`SAME`],
    /// Fortran order; else [`PERMUTED`]), so that the common orders' points are written
    /// with constant indices, from registers.
    fn emit_in<const AXIS: usize, const ORDER: u8>(
        &self,
        ids: &EdgeIds,
        vid: &mut [u32],
        out: &mut ChunkOut,
        k: usize,
    ) {
        let axis = AXIS;
        let ni = self.n[0];
        let wpr = ni.div_ceil(64);
        // The far end's offset in x, and the last x (exclusive) whose edge's ends both have
        // central differences in x.
        let di = usize::from(axis == 0);
        let i_end = ni - 1 - di;
        // Per word, the points first, then their normals: the square roots and divisions of
        // one word's points overlap instead of waiting on each other.
        let mut raw = [RawPoint::default(); 64];
        for (j, words) in ids.bits.chunks_exact(wpr).enumerate() {
            if words.iter().all(|&w| w == 0) {
                continue;
            }
            let row = self.edge_row(axis, j, k);
            for (wx, &word) in words.iter().enumerate() {
                let i0 = wx * 64;
                let mut w = word;
                let mut n = 0;
                let first = out.verts.len();
                while w != 0 {
                    let t = w.trailing_zeros() as usize;
                    w &= w - 1;
                    let i = i0 + t;
                    let p = [i, j, k];
                    // (the vertex's id: the points go out in this order)
                    vid[j * ni + i] = (first + n) as u32;
                    raw[n] = match (&row, self.fast) {
                        (Some(fr), Some((d, st))) if i >= 1 && i < i_end => {
                            let (b0, b1) = (fr.row0 + i, fr.row0 + i + fr.far);
                            let (g0, r0) = self.flat_end(d, st, b0, fr.inv[0], i);
                            let (g1, r1) = self.flat_end(d, st, b1, fr.inv[1], i + di);
                            // One test for both ends' six differences: the sum is finite
                            // when they all are. (Where finite ones overflow it, the general
                            // path makes the same point from the same differences.)
                            let sum = g0[0] + g0[1] + g0[2] + (g1[0] + g1[1] + g1[2]);
                            if sum.is_finite() {
                                self.edge_point_raw(axis, p, [g0, g1], [r0, r1])
                            } else {
                                self.edge_point_at(axis, p)
                            }
                        }
                        _ => self.edge_point_at(axis, p),
                    };
                    n += 1;
                }
                for rp in &raw[..n] {
                    out.verts.push(self.out_in::<ORDER>(rp.pos));
                    out.norms.push(self.out_in::<ORDER>(rp.normal(axis)));
                }
            }
        }
    }

    /// The row `(j, k)` of edges along `axis` in a contiguous volume, when both ends of its
    /// edges lie inside the grid in y and z (`None` otherwise).
    #[inline(always)]
    fn edge_row(&self, axis: usize, j: usize, k: usize) -> Option<FlatRow> {
        let (_, st) = self.fast?;
        let [_, nj, nk] = self.n;
        let (jq, kq) = (j + usize::from(axis == 1), k + usize::from(axis == 2));
        if st[0] != 1 || j == 0 || k == 0 || jq + 1 >= nj || kq + 1 >= nk {
            return None;
        }
        let inv = |j: usize, k: usize| [self.inv2[1][j], self.inv2[2][k]];
        Some(FlatRow {
            row0: j * st[1] + k * st[2],
            far: st[axis],
            inv: [inv(j, k), inv(jq, kq)],
        })
    }

    /// The central differences at flat index `b` = a grid point at x `i` inside the grid in
    /// every axis, with `inv` its y and z reciprocals (the arithmetic of [`Ctx::grad`], so
    /// the same bits where they are finite), and the value there less the level.
    #[inline(always)]
    fn flat_end(
        &self,
        d: &[T],
        st: [usize; 3],
        b: usize,
        inv: [f64; 2],
        i: usize,
    ) -> ([f64; 3], f64) {
        let x = <[T; 3]>::try_from(&d[b - 1..b + 2]).expect("three values");
        let c = |o: usize| d[b + o].to_f64() - d[b - o].to_f64();
        let gx = (x[2].to_f64() - x[0].to_f64()) * self.inv2[0][i];
        let gy = c(st[1]) * inv[0];
        let gz = c(st[2]) * inv[1];
        ([gx, gy, gz], x[1].to_f64() - self.level)
    }

    /// Creates the vertices of plane `kk`'s marked x then y edges; returns the first's id.
    fn emit_plane(&self, sc: &mut Scratch, out: &mut ChunkOut, kk: usize) -> u32 {
        let base = out.verts.len() as u32;
        let pl = &sc.planes[kk & 1];
        let [vx, vy] = vid_planes(&mut sc.vid, self.n, kk);
        self.emit::<0>(&pl.x, vx, out, kk);
        self.emit::<1>(&pl.y, vy, out, kk);
        if self.block.is_some() {
            self.key_edges(&pl.x, 0, kk, out);
            self.key_edges(&pl.y, 1, kk, out);
        }
        base
    }

    /// Gives the marked x then y edges of plane `kk`, which the next chunk creates, their
    /// ids here: [`FOREIGN`] and their rank among that chunk's first vertices.
    fn foreign_plane(&self, sc: &mut Scratch, kk: usize) {
        let ni = self.n[0];
        let wpr = ni.div_ceil(64);
        let pl = &sc.planes[kk & 1];
        let mut rank = FOREIGN;
        for (ids, vid) in [&pl.x, &pl.y]
            .into_iter()
            .zip(vid_planes(&mut sc.vid, self.n, kk))
        {
            for (r, words) in ids.bits.chunks_exact(wpr).enumerate() {
                for (wx, &word) in words.iter().enumerate() {
                    let mut w = word;
                    while w != 0 {
                        vid[r * ni + wx * 64 + w.trailing_zeros() as usize] = rank;
                        rank += 1;
                        w &= w - 1;
                    }
                }
            }
        }
    }

    fn run(&self) -> Contoured {
        let [ni, nj, nk] = self.n;
        let nslab = nk - 1;
        // Chunks of slabs fixed by the volume alone (vertex order follows the chunks, so the
        // mesh does not depend on the thread count).
        let starts = chunk_starts(nslab);
        let nchunks = starts.len() - 1;
        let next = AtomicUsize::new(0);
        // The most faces per slab of the chunks so far.
        let seen = AtomicUsize::new(0);
        let sink = std::sync::Mutex::new(Sink::new(&starts));
        let workers = rayon::current_num_threads().clamp(1, nchunks);
        crate::cancel::begin(nchunks);
        // Each worker takes the next chunk in order (not rayon's halving of the range, which
        // would leave the second half waiting for the first).
        (0..workers).into_par_iter().for_each(|_| {
            let mut sc = Scratch::pooled(ni, nj);
            loop {
                // a stop asked for (Ctrl-C): leave the remaining chunks
                if crate::cancel::requested() {
                    break;
                }
                let c = next.fetch_add(1, Relaxed);
                if c >= nchunks {
                    break;
                }
                let lock = || {
                    sink.lock()
                        .unwrap_or_else(std::sync::PoisonError::into_inner)
                };
                let buf = lock().buffer();
                // A worker's first chunk reserves from what the others' made per slab.
                sc.faces_per_slab = sc.faces_per_slab.max(seen.load(Relaxed));
                let out = self.chunk(&mut sc, buf, starts[c], starts[c + 1]);
                if crate::cancel::requested() {
                    break; // an incomplete chunk is not passed on
                }
                seen.fetch_max(sc.faces_per_slab, Relaxed);
                lock().put(c, out);
                crate::cancel::advance(1);
            }
            sc.recycle();
        });
        let sink = sink.into_inner().unwrap_or_else(|e| e.into_inner());
        if crate::cancel::requested() {
            // incomplete: the caller that asked for the stop discards it
            return Contoured::default();
        }
        debug_assert_eq!(sink.next, nchunks, "every chunk passed on");
        sink.finish()
    }

    /// Contours slabs `k0..k1` into `out` (an empty buffer).
    fn chunk(&self, sc: &mut Scratch, mut out: ChunkOut, k0: usize, k1: usize) -> ChunkOut {
        let [ni, nj, nk] = self.n;
        // Reserve from what this worker's previous chunk produced per slab (avoids regrowth).
        let est_f = sc.faces_per_slab * (k1 - k0) * 9 / 8;
        let fresh = out.faces.capacity() == 0;
        out.faces.reserve(est_f);
        out.verts.reserve(est_f / 2 + 16);
        out.norms.reserve(est_f / 2 + 16);
        if fresh {
            // a new buffer of a large mesh (pooled ones were advised when they were new)
            advise_huge_pages(&out.faces);
            advise_huge_pages(&out.verts);
            advise_huge_pages(&out.norms);
        }
        // Planes k0 - 1 (for the validity of plane k0's edges), k0 and k0 + 1.
        for kk in k0.saturating_sub(1)..(k0 + 2).min(nk) {
            let sl = kk % 3;
            sc.valid[sl] = self.sign_plane(kk, sc, sl);
        }
        self.mark_plane(sc, k0);
        sc.planes[k0 & 1].base = self.emit_plane(sc, &mut out, k0);
        let tb = table::tables();
        let wpr = ni.div_ceil(64);
        // A block's cells in a row: those of its window.
        let cols = self.block.as_ref().map(|_| {
            let mut c = EdgeIds {
                bits: vec![u64::MAX; wpr],
                ..EdgeIds::default()
            };
            clip(&mut c, wpr, 0..1, self.win[0][0]..self.win[0][1]);
            c.bits
        });
        for k in k0..k1 {
            // a stop asked for (once per slab of ni * nj cells): the chunk is discarded
            if crate::cancel::requested() {
                break;
            }
            if k + 2 < nk {
                let sl = (k + 2) % 3;
                sc.valid[sl] = self.sign_plane(k + 2, sc, sl);
            }
            self.mark_z(sc, k);
            sc.z_base = out.verts.len() as u32;
            let plane = ni * nj;
            self.emit::<2>(&sc.z, &mut sc.vid[4 * plane..5 * plane], &mut out, k);
            if self.block.is_some() {
                self.key_edges(&sc.z, 2, k, &mut out);
            }
            // The top plane: this chunk's, or the next chunk's first plane.
            self.mark_plane(sc, k + 1);
            sc.planes[(k + 1) & 1].base = if k + 1 < k1 || k1 == self.win[2][1] {
                self.emit_plane(sc, &mut out, k + 1)
            } else {
                self.foreign_plane(sc, k + 1);
                FOREIGN
            };
            let (lo, hi) = (k % 3, (k + 1) % 3);
            // The row buffers leave the scratch for the slab, which the cells then only read.
            let (mut qrow, mut act) = (std::mem::take(&mut sc.qrow), std::mem::take(&mut sc.act));
            let vid = std::mem::take(&mut sc.vid);
            // Per cell edge, its id's offset in `vid` from the cell's point.
            let voff = EDGE_FAM.map(|(f, di, dj)| {
                let slot = match f {
                    4 => 4,
                    f => 2 * ((k + usize::from(f >= 2)) & 1) + usize::from(f & 1),
                };
                slot * plane + dj as usize * ni + di as usize
            });
            let all_valid = sc.valid[lo] && sc.valid[hi];
            if !all_valid {
                self.ensure_coded(sc, k);
                self.ensure_coded(sc, k + 1);
            }
            let ids = SlabIds::new(sc, k, wpr);
            let word = |f: usize, jj: usize, wx: usize| ids.fam[f].bits[jj * wpr + wx];
            act.resize(wpr, 0);
            for j in self.win[1][0]..self.win[1][1] {
                let u = [
                    sc.uni[lo][j],
                    sc.uni[lo][j + 1],
                    sc.uni[hi][j],
                    sc.uni[hi][j + 1],
                ];
                if u.contains(&0) || (u[0] < 4 && u.iter().all(|&x| x == u[0])) {
                    continue;
                }
                // The row's cells with a marked edge, 64 at a time: exactly its valid cells
                // that are neither all below nor all above (such a cell has an edge across,
                // marked since its ends are valid and a valid cell, this one, uses it), plus,
                // where a plane has invalid points, cells with an invalid corner.
                // Cell i has the x edges at i and the y and z edges at i and i + 1.
                let yz = |wx: usize| {
                    word(1, j, wx) | word(3, j, wx) | word(4, j, wx) | word(4, j + 1, wx)
                };
                let mut count = 0;
                // The corners' above-the-level bits, in the order of the corners' numbers.
                let bits = |sl: usize, jj: usize| &sc.above[sl][jj * wpr..(jj + 1) * wpr];
                let rows = [bits(lo, j), bits(lo, j + 1), bits(hi, j), bits(hi, j + 1)];
                if all_valid {
                    // Cells whose eight corners are not all above and not all below (a bit
                    // per cell: its points i, i + 1).
                    let (mut and, mut or) = (0u64, 0u64);
                    for wx in (0..wpr).rev() {
                        let (and_on, or_on) = (and, or);
                        and = rows.iter().fold(u64::MAX, |m, r| m & r[wx]);
                        or = rows.iter().fold(0, |m, r| m | r[wx]);
                        // (the next point's bits, at the cell's place)
                        let and2 = and & ((and >> 1) | (and_on << 63));
                        let or2 = or | (or >> 1) | (or_on << 63);
                        act[wx] = or2 & !and2;
                        count += act[wx].count_ones() as usize;
                    }
                } else {
                    let mut next = yz(0);
                    for (wx, cells) in act.iter_mut().enumerate() {
                        let here = next;
                        next = if wx + 1 < wpr { yz(wx + 1) } else { 0 };
                        let x = word(0, j, wx)
                            | word(0, j + 1, wx)
                            | word(2, j, wx)
                            | word(2, j + 1, wx);
                        *cells = x | here | (here >> 1) | (next << 63);
                        count += cells.count_ones() as usize;
                    }
                }
                // (no cell at the last point)
                act[(ni - 1) / 64] &= !(1u64 << ((ni - 1) % 64));
                if let Some(cols) = &cols {
                    act.iter_mut().zip(cols).for_each(|(a, c)| *a &= c);
                }
                let signs = &sc.signs;
                let row = |sl: usize, jj: usize| &signs[sl][jj * ni..(jj + 1) * ni];
                let (a, b, c, d) = (row(lo, j), row(lo, j + 1), row(hi, j), row(hi, j + 1));
                // A cell's eight corner codes (two bits each, sign and validity) in the order
                // of its corners' numbers: from the four rows' codes per point, made for the
                // whole row by vector where cells are many, else read per cell.
                let code = |a: u8, b: u8, c: u8, d: u8| a | (b << 2) | (c << 4) | (d << 6);
                let dense = !all_valid && count * 16 > ni;
                if dense {
                    for ((((q, &a), &b), &c), &d) in qrow.iter_mut().zip(a).zip(b).zip(c).zip(d) {
                        *q = code(a, b, c, d);
                    }
                }
                for (wx, &w) in act.iter().enumerate() {
                    let mut w = w;
                    while w != 0 {
                        let i = wx * 64 + w.trailing_zeros() as usize;
                        w &= w - 1;
                        let case = if all_valid {
                            // Points i and i + 1 of each row (the pair may straddle words).
                            let (w, b) = (i / 64, i % 64);
                            let pair = |r: &[u64]| {
                                let next = if b == 63 { r[w + 1] << 1 } else { 0 };
                                (((r[w] >> b) | next) & 3) as u8
                            };
                            rows.iter()
                                .enumerate()
                                .fold(0, |c, (q, r)| c | pair(r) << (2 * q))
                        } else {
                            let (q0, q1) = if dense {
                                (qrow[i], qrow[i + 1])
                            } else {
                                let q = |i: usize| code(a[i], b[i], c[i], d[i]);
                                (q(i), q(i + 1))
                            };
                            if q0 & q1 & 0xAA != 0xAA {
                                continue;
                            }
                            (q0 & 0x55) | ((q1 & 0x55) << 1)
                        };
                        let at = j * ni + i;
                        let id = |e: usize| {
                            let id = vid[at + voff[e]];
                            debug_assert_eq!(id, ids.id(e, i, j), "edge {e} at ({i}, {j})");
                            id
                        };
                        self.cell(tb, id, &mut out, [i, j, k], case);
                    }
                }
            }
            (sc.qrow, sc.act, sc.vid) = (qrow, act, vid);
        }
        sc.faces_per_slab = out.faces.len() / (k1 - k0).max(1);
        out
    }

    #[allow(clippy::too_many_arguments)]
    fn cell(
        &self,
        tb: &table::Tables,
        id: impl Fn(usize) -> u32,
        out: &mut ChunkOut,
        p: [usize; 3],
        case: u8,
    ) {
        let am = tb.amb[case as usize];
        // The corner values, and the asymptotic decider on the ambiguous faces, branch-free
        // (on noisy data which faces are ambiguous is a coin toss): bit f when the face's
        // positive diagonal's product exceeds the other's (ties count as separated).
        let mut r = [0.0f64; 8];
        let mut fb = 0u8;
        if am != 0 {
            r = self.corners(p);
            for (f, q) in table::FACE_CORNERS.iter().enumerate() {
                let q = q.map(|c| c as usize);
                let (d02, d13) = (r[q[0]] * r[q[2]], r[q[1]] * r[q[3]]);
                let pos = (case >> q[0]) & 1 == 1;
                fb |= u8::from((pos & (d02 > d13)) | (!pos & (d13 > d02))) << f;
            }
            fb &= am;
        }
        let key = tb.key(case, am, fb);
        let mut v = tb.hot[key];
        if v.test {
            let cfg = &tb.cfg[key];
            if am == 0 {
                r = self.corners(p);
            }
            let mut comp: [Option<[u8; 8]>; 2] = [None, None];
            for (t, cd) in cfg.cands.iter().enumerate() {
                let slot = cd.positive as usize;
                let cc = *comp[slot].get_or_insert_with(|| interior::components(&r, cd.positive));
                if cc[cd.c1 as usize] == cc[cd.c2 as usize] {
                    v = cfg.variants[t + 1];
                    break;
                }
            }
        }
        // This cell's edge vertices: each edge the triangles use, once (the variant's mask).
        let mut local = [NONE; 16];
        let mut used = v.used;
        while used != 0 {
            let e = used.trailing_zeros() as usize;
            used &= used - 1;
            local[e] = id(e);
        }
        // Triangles in output winding (the table's or its mirror, chosen once per volume).
        let tris = if self.flip { &tb.tris_flip } else { &tb.tris };
        let ts = &tris[v.tri0 as usize..v.tri0 as usize + v.ntri as usize];
        if v.next == 0 {
            let id = |c: u8| local[c as usize & 15];
            out.faces
                .extend(ts.iter().map(|t| [id(t[0]), id(t[1]), id(t[2])]));
        } else {
            self.cell_extras(tb, v, p, &local, ts, out);
        }
    }

    /// The rest of [`Ctx::cell`] for a variant with extra (centroid) vertices: creates them,
    /// then the triangles, whose ids `12..` are those vertices.
    #[inline(never)]
    fn cell_extras(
        &self,
        tb: &table::Tables,
        v: table::Variant,
        p: [usize; 3],
        local: &[u32; 16],
        ts: &[[u8; 3]],
        out: &mut ChunkOut,
    ) {
        let mut ext = [0u32; 32];
        let ext0 = v.ext0 as usize;
        for (x, m) in tb.extras[ext0..ext0 + v.next as usize].iter().enumerate() {
            let (mut ps, mut ns, mut cnt) = ([0.0f64; 3], [0.0f64; 3], 0.0);
            let mut first = None;
            for e in 0..12 {
                if m & (1 << e) != 0 {
                    let (axis, q) = edge_origin(e, p);
                    let (pp, nn) = self.edge_point(axis, q);
                    first.get_or_insert(nn);
                    for a in 0..3 {
                        ps[a] += pp[a];
                        ns[a] += nn[a];
                    }
                    cnt += 1.0;
                }
            }
            let mut len = (ns[0] * ns[0] + ns[1] * ns[1] + ns[2] * ns[2]).sqrt();
            if len < 1e-9 {
                // Opposite normals cancel (a ring vertex between two sheets): take one.
                ns = first.unwrap_or([1.0, 0.0, 0.0]);
                len = 1.0;
            }
            let mut pos = ps.map(|c| c / cnt);
            if m & table::TOWARD_CENTRE != 0 {
                for a in 0..3 {
                    let g = self.g[a];
                    let centre = 0.5 * (g[p[a]] + g[p[a] + 1]);
                    pos[a] = 0.5 * pos[a] + 0.5 * centre;
                }
            }
            out.verts.push(self.out(pos));
            out.norms.push(self.out(ns.map(|c| c / len)));
            if self.block.is_some() {
                self.key_extra(p, x, out);
            }
            ext[x] = (out.verts.len() - 1) as u32;
        }
        let id = |i: u8| {
            if i >= 12 {
                ext[(i - 12) as usize]
            } else {
                local[i as usize]
            }
        };
        out.faces.extend(ts.iter().map(|t| t.map(id)));
    }
}

/// The grid point an edge starts from, and its axis.
#[inline]
const fn edge_origin(e: usize, p: [usize; 3]) -> (usize, [usize; 3]) {
    let axis = e / 4;
    let (b0, b1) = (e & 1, (e >> 1) & 1);
    let [i, j, k] = p;
    let q = match axis {
        0 => [i, j + b0, k + b1],
        1 => [i + b0, j, k + b1],
        _ => [i + b0, j + b1, k],
    };
    (axis, q)
}

/// The first slabs of the chunks of `nslab` slabs, and `nslab` at the end: 24 chunks (or
/// one per slab) whose sizes fall linearly from about a twelfth of the slabs to one slab, so
/// that the workers' last chunks are short and they finish together (measured on the noise
/// volume: with 16 equal chunks one of two workers sat idle for 5-68 ms at the end of a
/// 530-730 ms call, with these 3-9 ms).
fn chunk_starts(nslab: usize) -> Vec<usize> {
    const N: usize = 24;
    let n = N.min(nslab.max(1));
    // Sizes in proportion to 2 (n - t) - 1 (they sum to n²), rounded down, the slabs left
    // over one each to the first (largest) chunks: non-increasing; empty ones dropped.
    let mut sizes: Vec<usize> = (0..n)
        .map(|t| nslab * (2 * (n - t) - 1) / (n * n))
        .collect();
    let left = nslab - sizes.iter().sum::<usize>();
    sizes.iter_mut().take(left).for_each(|s| *s += 1);
    let mut starts = vec![0];
    for s in sizes.into_iter().filter(|&s| s > 0) {
        starts.push(starts[starts.len() - 1] + s);
    }
    starts
}

/// `1 / (g[i + 1] - g[i - 1])` for the inner points of a grid, 0 at its two ends.
fn central_reciprocals(g: &[f64]) -> Vec<f64> {
    let n = g.len();
    (0..n)
        .map(|i| {
            if i > 0 && i + 1 < n {
                1.0 / (g[i + 1] - g[i - 1])
            } else {
                0.0
            }
        })
        .collect()
}

fn split<'a, X>(v: &'a mut [X], off: &[usize]) -> Vec<&'a mut [X]> {
    let mut out = Vec::with_capacity(off.len() - 1);
    let mut rest = v;
    for w in off.windows(2) {
        let (a, b) = rest.split_at_mut(w[1] - w[0]);
        out.push(a);
        rest = b;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::{chunk_starts, mark_bits, mark_edges, pack_above, EdgeIds, Sample};
    use rand_core::{Rng, SeedableRng};

    #[test]
    fn edges_marked_from_bits_equal_those_marked_from_codes() {
        // Valid planes of random signs (a few rows uniform), rows that end inside a word or
        // on a word's end: the x, y and z edges marked 64 at a time from the packed bits are
        // those marked from the codes 16 at a time.
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        let sizes: [(usize, usize); 7] = [
            (2, 2),
            (5, 3),
            (64, 4),
            (65, 7),
            (70, 5),
            (128, 3),
            (200, 6),
        ];
        for (ni, nj) in sizes {
            let wpr = ni.div_ceil(64);
            let plane = |rng: &mut rand_pcg::Pcg64Mcg| -> Vec<u8> {
                (0..ni * nj)
                    .map(|p| {
                        let uniform = (p / ni) % 3 == 1;
                        2 | if uniform {
                            1
                        } else {
                            (rng.next_u32() & 1) as u8
                        }
                    })
                    .collect()
            };
            let (a, b) = (plane(&mut rng), plane(&mut rng));
            let pack = |c: &[u8]| {
                let mut bits = vec![0; wpr * nj];
                for (row, out) in c.chunks(ni).zip(bits.chunks_mut(wpr)) {
                    pack_above(row, out);
                }
                bits
            };
            let (pa, pb) = (pack(&a), pack(&b));
            let marked = |f: &dyn Fn(&mut EdgeIds)| {
                let mut ids = EdgeIds::default();
                f(&mut ids);
                ids.bits
            };
            let no = |_: usize| false;
            let all = |_: usize, _: usize| true;
            let cases: [(&str, Vec<u64>, Vec<u64>); 3] = [
                (
                    "x",
                    marked(&|ids| mark_bits(ids, &pa, &pa, wpr, nj, ni - 1, true)),
                    marked(&|ids| mark_edges(ids, &a, &a, ni, nj, ni - 1, 1, no, all)),
                ),
                (
                    "y",
                    marked(&|ids| mark_bits(ids, &pa, &pa[wpr..], wpr, nj - 1, ni, false)),
                    marked(&|ids| mark_edges(ids, &a, &a, ni, nj - 1, ni, ni, no, all)),
                ),
                (
                    "z",
                    marked(&|ids| mark_bits(ids, &pa, &pb, wpr, nj, ni, false)),
                    marked(&|ids| mark_edges(ids, &a, &b, ni, nj, ni, 0, no, all)),
                ),
            ];
            for (what, from_bits, from_codes) in cases {
                let some = from_codes.iter().any(|&w| w != 0);
                assert!(some || ni < 64, "{what} {ni}x{nj}: no edges");
                assert_eq!(from_bits, from_codes, "{what} edges, {ni}x{nj}");
            }
        }
    }

    /// The generic codes (the value widened to f64 and compared with the level).
    fn wide(row: &[f32], level: f64) -> Vec<u8> {
        row.iter()
            .map(|&v| {
                let r = f64::from(v) - level;
                (r > 0.0) as u8 | ((!r.is_nan() as u8) << 1)
            })
            .collect()
    }

    #[test]
    fn chunks_cover_the_slabs_and_shrink_to_one() {
        for nslab in [1, 2, 5, 23, 24, 25, 127, 255, 511, 1023] {
            let st = chunk_starts(nslab);
            assert_eq!((st[0], *st.last().unwrap()), (0, nslab), "{nslab}");
            let sizes: Vec<usize> = st.windows(2).map(|w| w[1] - w[0]).collect();
            assert!(sizes.iter().all(|&s| s >= 1), "{nslab}: {sizes:?}");
            assert!(sizes.windows(2).all(|w| w[0] >= w[1]), "{nslab}: {sizes:?}");
            let n = sizes.len();
            assert!(
                n <= nslab.min(24) && 2 * n >= nslab.min(24),
                "{nslab}: {sizes:?}"
            );
            if nslab >= 255 {
                // the last chunk is a slab or two, the first about a twelfth of them
                assert!(
                    *sizes.last().unwrap() <= 2 * nslab / 255,
                    "{nslab}: {sizes:?}"
                );
                assert!(sizes[0] <= nslab / 11, "{nslab}: {sizes:?}");
            }
        }
    }

    #[test]
    fn f32_codes_match_the_f64_comparison() {
        let mut row: Vec<f32> = vec![f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 0.0, -0.0];
        let levels = [
            0.1,
            -0.1,
            1.0 / 3.0,
            0.0,
            1e39,
            -1e39,
            1e-46,
            0.5,
            f64::from(0.1f32),
        ];
        for &l in &levels {
            let a = l as f32;
            for k in -3i32..=3 {
                let mut v = a;
                for _ in 0..k.unsigned_abs() {
                    v = if k > 0 { v.next_up() } else { v.next_down() };
                }
                row.push(v);
            }
        }
        // Every value in every lane of the 16-wide path and in its scalar tail.
        for shift in 0..16 {
            row.rotate_left(1);
            for &l in &levels {
                let mut out = vec![0u8; row.len()];
                let mut bits = vec![u64::MAX; row.len().div_ceil(64)];
                f32::codes(&row, l, &mut out, &mut bits);
                let want = wide(&row, l);
                assert_eq!(out, want, "level {l}, shift {shift}");
                // bit i: code i's bit 0; past the row's end, clear
                let from_codes: Vec<u64> = (0..bits.len())
                    .map(|w| {
                        want.iter()
                            .enumerate()
                            .skip(64 * w)
                            .take(64)
                            .fold(0, |b, (i, &c)| b | u64::from(c & 1) << (i % 64))
                    })
                    .collect();
                assert_eq!(bits, from_codes, "level {l}, shift {shift}");
                // The bits alone, and whether the row has no NaN: with the NaN, and without
                // it (the infinities of both signs still meet in the running sum).
                let mut alone = vec![u64::MAX; bits.len()];
                assert!(
                    !f32::above(&row, l, &mut alone),
                    "level {l}, shift {shift}: NaN"
                );
                assert_eq!(alone, bits, "level {l}, shift {shift}");
                let no_nan: Vec<f32> = row
                    .iter()
                    .map(|&v| if v.is_nan() { 0.0 } else { v })
                    .collect();
                assert!(
                    f32::above(&no_nan, l, &mut alone),
                    "level {l}, shift {shift}: no NaN"
                );
            }
        }
    }
}
