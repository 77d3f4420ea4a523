//! The process-wide memory policy of the mesher: what is kept between calls, and how large
//! buffers are backed.
//!
//! Repeated contouring (a level slider, one level after another, the frames of a 4D array)
//! would otherwise page-fault its way through fresh allocations on every call. So the chunk
//! outputs and the per-worker scratch of a call are kept for the next one in two pools of
//! bounded size ([`OUT_POOL`], [`SCRATCH_POOL`]); large mesh arrays are kept a few seconds
//! after their owner lets them go ([`reuse`]); a mesh projected past the hold limit
//! ([`set_hold_limit`]) is gathered into such arrays as it is made; and new large buffers ask
//! for transparent huge pages ([`advise_huge_pages`]). None of it changes a mesh: only where
//! its bytes are written.

mod pool;
pub mod reuse;

use std::sync::atomic::{AtomicUsize, Ordering::Relaxed};

pub(crate) use pool::{Pool, Pooled};

use crate::isosurface::{ChunkOut, Scratch};

/// Chunk outputs kept between calls with their capacity, so that repeated contouring writes
/// into memory that is already mapped, and chunks grow without copies; at most
/// [`OUT_POOL_BYTES`] in all.
pub(crate) static OUT_POOL: Pool<ChunkOut> = Pool::new(OUT_POOL_BYTES);
/// The most memory [`OUT_POOL`] keeps.
pub(crate) const OUT_POOL_BYTES: usize = 96 << 20;
/// The largest kept array a chunk takes (a chunk is about a twelfth of the slabs or less).
pub(crate) const KEPT_CHUNK_BYTES: usize = 64 << 20;

/// Scratch of earlier calls, for later ones on planes of the same size (made anew per call,
/// its pages would be faulted in again), at most [`SCRATCH_POOL_BYTES`] in all.
pub(crate) static SCRATCH_POOL: Pool<Scratch> = Pool::new(SCRATCH_POOL_BYTES);
/// The most memory [`SCRATCH_POOL`] keeps.
pub(crate) const SCRATCH_POOL_BYTES: usize = 16 << 20;

/// A mesh projected (from its chunks so far) past this many bytes is gathered as it is made,
/// into arrays that [`reuse`] can keep: a large mesh is then written once, into memory that
/// is already mapped, with no gathering pass after the chunks; below it, holding the chunks
/// is as fast or faster.
static HOLD_BYTES: AtomicUsize = AtomicUsize::new(4 << 20);

/// The projected mesh size past which the mesh is gathered as it is made.
#[inline]
pub(crate) fn hold_limit() -> usize {
    HOLD_BYTES.load(Relaxed)
}

/// Sets the projected mesh size past which the mesh is gathered as it is made (default
/// 4 MiB; for tests: both ways give the same mesh) and returns the previous one.
#[doc(hidden)]
pub fn set_hold_limit(bytes: usize) -> usize {
    HOLD_BYTES.swap(bytes, Relaxed)
}

/// Asks the kernel to back `v`'s allocation with transparent huge pages where it can (as
/// numpy does for its large arrays): writing a mesh of hundreds of megabytes then costs a few
/// hundred page faults instead of a few hundred thousand. Best effort: nothing changes where
/// huge pages are off or the call fails.
pub(crate) fn advise_huge_pages<T>(v: &Vec<T>) {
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
