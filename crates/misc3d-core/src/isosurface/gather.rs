//! The chunks' outputs ([`ChunkOut`]) and their gathering, in order, into one mesh: held as
//! they are for a small mesh (the caller gathers them into arrays it allocates:
//! [`Contoured`]), appended as they come for a large one ([`Sink`]).

use rayon::prelude::*;

use super::IsoMesh;
use crate::error::{Error, Result};
use crate::memory::{self, reuse, Pooled, OUT_POOL};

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
    ///
    /// # Panics
    ///
    /// Never: the arrays it fills are made of the counted sizes.
    pub fn into_mesh(self) -> IsoMesh {
        match self {
            Contoured::Mesh(m) => m,
            parts @ Contoured::Parts { .. } => {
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
    ///
    /// # Errors
    ///
    /// Arrays of other sizes (`vertices`).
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
/// the hold limit ([`memory::set_hold_limit`]), they are appended to the mesh's own arrays as soon as the chunks before
/// them are, so a large mesh is written once and its chunk buffers stay few.
#[derive(Default)]
pub(super) struct Sink {
    /// Finished chunks waiting for an earlier one.
    waiting: Vec<Option<ChunkOut>>,
    /// The chunks' first slabs, and the number of slabs at the end.
    starts: Vec<usize>,
    /// The next chunk in order.
    pub(super) next: usize,
    /// Chunks held in order, with the running counts before each (and after the last).
    held: Vec<ChunkOut>,
    voff: Vec<usize>,
    foff: Vec<usize>,
    /// The bytes of the held chunks' contents.
    held_bytes: usize,
    /// The mesh gathered so far, once the projected mesh passes the hold limit.
    mesh: Option<IsoMesh>,
    /// Chunk buffers already appended to `mesh`, for the workers' next chunks: a call keeps
    /// the few it has in flight however large they are (the global pool keeps at most
    /// [`memory::OUT_POOL_BYTES`] between calls), so a large mesh's chunks are written into memory that
    /// is already mapped.
    spare: Vec<ChunkOut>,
}

impl Sink {
    pub(super) fn new(starts: &[usize]) -> Self {
        Sink {
            waiting: (1..starts.len()).map(|_| None).collect(),
            starts: starts.to_vec(),
            voff: vec![0],
            foff: vec![0],
            ..Sink::default()
        }
    }

    /// Takes chunk `c`'s output and passes on every chunk that is now next in line.
    pub(super) fn put(&mut self, c: usize, out: ChunkOut) {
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
            if self.mesh.is_some() || projected > memory::hold_limit() {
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
    pub(super) fn buffer(&mut self) -> ChunkOut {
        self.spare.pop().unwrap_or_else(ChunkOut::pooled)
    }

    pub(super) fn finish(mut self) -> Contoured {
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

pub(super) const FOREIGN: u32 = 1 << 31;

/// One chunk's share of the mesh.
#[derive(Default)]
pub struct ChunkOut {
    pub(super) verts: Vec<[f32; 3]>,
    pub(super) norms: Vec<[f32; 3]>,
    /// Triangles; an index with [`FOREIGN`] set is a vertex of the next chunk's first plane
    /// (its rank there: that chunk creates those vertices first, in rank order).
    pub(super) faces: Vec<[u32; 3]>,
    /// A block's vertices' global keys and [`super::block::OWNED`] / [`super::block::SHARED`] flags (empty
    /// elsewhere).
    pub(super) keys: Vec<u64>,
    pub(super) flags: Vec<u8>,
}

impl ChunkOut {
    /// The bytes of its contents (what the mesh will hold of it).
    fn len_bytes(&self) -> usize {
        (self.verts.len() + self.norms.len() + self.faces.len()) * 12
    }
    /// A cleared output with capacity from earlier calls: a pooled one, else the arrays of
    /// chunks the pool had no room for, kept a few seconds (see [`reuse`]), else new ones.
    fn pooled() -> ChunkOut {
        if let Some(o) = OUT_POOL.pop() {
            return o;
        }
        ChunkOut {
            verts: reuse::take_kept(memory::KEPT_CHUNK_BYTES).unwrap_or_default(),
            norms: reuse::take_kept(memory::KEPT_CHUNK_BYTES).unwrap_or_default(),
            faces: reuse::take_kept(memory::KEPT_CHUNK_BYTES).unwrap_or_default(),
            ..ChunkOut::default()
        }
    }
    /// Returns a cleared output to the pool, or, past [`memory::OUT_POOL_BYTES`], its arrays to
    /// [`reuse`]'s shelves (a large mesh's call has more chunk buffers in flight than the
    /// pool keeps).
    fn recycle(o: ChunkOut) {
        let Err(o) = OUT_POOL.keep(o.cleared()) else {
            return;
        };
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

impl Pooled for ChunkOut {
    /// The bytes of its buffers.
    fn bytes(&self) -> usize {
        self.verts.capacity() * 12 + self.norms.capacity() * 12 + self.faces.capacity() * 12
    }
}

/// `v` cut into consecutive pieces of `off`'s differences (`off` starts at 0).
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
