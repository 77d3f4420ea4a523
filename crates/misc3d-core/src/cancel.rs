//! Cooperative cancellation of long work (Ctrl-C in Python), and its progress.
//!
//! The long loops (contouring's chunks of slabs, the rasteriser's bands of rows, kde3d's
//! planes, the lighting of large meshes) look at [`requested`] between chunks, never per cell,
//! and stop early when it is set; what they return then is incomplete and the caller that
//! asked for the stop discards it. The flag is one per process: the Python binding sets it
//! when the user presses Ctrl-C during a call and clears it once the work has stopped, so the
//! core knows nothing of Python or signals.

//!
//! The same loops count the chunks they have done ([`begin`], [`advance`]), so that the
//! binding can show a progress bar of the call it waits for ([`progress`]).

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

static FLAG: AtomicBool = AtomicBool::new(false);
static DONE: AtomicUsize = AtomicUsize::new(0);
static TOTAL: AtomicUsize = AtomicUsize::new(0);

/// Whether a stop was asked for (one relaxed load: cheap enough for every chunk).
#[inline]
pub fn requested() -> bool {
    FLAG.load(Ordering::Relaxed)
}

/// Asks the running work to stop at its next chunk.
pub fn request() {
    FLAG.store(true, Ordering::Relaxed);
}

/// Clears the request (after the work has stopped).
pub fn clear() {
    FLAG.store(false, Ordering::Relaxed);
}

/// A long loop of `total` chunks starts (its progress restarts at 0).
pub fn begin(total: usize) {
    DONE.store(0, Ordering::Relaxed);
    TOTAL.store(total, Ordering::Relaxed);
}

/// `n` more chunks are done.
#[inline]
pub fn advance(n: usize) {
    DONE.fetch_add(n, Ordering::Relaxed);
}

/// `(done, total)` chunks of the loop running now (`total` 0: none started yet).
pub fn progress() -> (usize, usize) {
    let t = TOTAL.load(Ordering::Relaxed);
    (DONE.load(Ordering::Relaxed).min(t), t)
}
