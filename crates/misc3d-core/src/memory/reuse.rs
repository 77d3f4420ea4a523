//! Large mesh arrays kept for a few seconds after their owner lets them go, so that the next
//! large mesh is written into memory that is already mapped.
//!
//! A mesh of hundreds of megabytes written into fresh memory spends much of its time in the
//! kernel: every page is faulted in and zeroed first. Repeated contouring — a level slider,
//! the frames of a 4D array, a benchmark loop — frees one such mesh just before making the
//! next (or just after: then the next but one takes it). The Python bindings hand a large
//! mesh's arrays to numpy with an owner that gives them back here ([`give`]) when numpy frees
//! them; the next large mesh takes them ([`take`]). The chunk buffers of a large mesh's call
//! that the chunk pool has no room for are kept here too.
//!
//! Like an allocator's decay of freed memory (jemalloc keeps it 10 s by default), the arrays
//! are kept for at most [`KEEP`] and [`max_bytes`] in all, the largest ones marked free to
//! reclaim under memory pressure ([`LAZY_FREE_BYTES`]); a background thread, running only
//! while something is kept, frees what has not been taken by then. Arrays below
//! [`MIN_BYTES`] are not kept (they cost little to fault in, and the C allocator often reuses
//! them). Kept arrays are empty.
//!
//! The process keeps one `Store` of shelves, which the functions here use; a test can make
//! its own.

use std::sync::{Condvar, Mutex};
use std::time::{Duration, Instant};

/// How long an array is kept.
pub const KEEP: Duration = Duration::from_secs(5);
/// The most memory kept on any machine (see [`max_bytes`]).
pub const MAX_BYTES: usize = 1 << 30;

/// The most memory kept here: [`MAX_BYTES`], or a sixteenth of the machine's memory where
/// that is less (256 MiB on a 4 GiB machine).
pub fn max_bytes() -> usize {
    static MAX: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *MAX.get_or_init(|| {
        let total = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
            let kib = m.lines().find_map(|l| l.strip_prefix("MemTotal:"))?;
            kib.trim()
                .trim_end_matches("kB")
                .trim()
                .parse::<usize>()
                .ok()
        });
        total.map_or(MAX_BYTES, |kib| MAX_BYTES.min(kib * 1024 / 16))
    })
}

/// The smallest array kept.
pub const MIN_BYTES: usize = 1 << 20;

/// The smallest kept array whose pages are marked free to reclaim (`MADV_FREE`): marking
/// costs more than the calls of smaller meshes can spare.
pub const LAZY_FREE_BYTES: usize = 64 << 20;

/// The rows a mesh array holds: vertices and normals, or faces.
pub trait Row: Copy + Send + 'static {
    #[doc(hidden)]
    fn shelf(shelves: &mut Shelves) -> &mut Vec<Kept<Self>>;
}

impl Row for [f32; 3] {
    fn shelf(shelves: &mut Shelves) -> &mut Vec<Kept<Self>> {
        &mut shelves.f32
    }
}

impl Row for [u32; 3] {
    fn shelf(shelves: &mut Shelves) -> &mut Vec<Kept<Self>> {
        &mut shelves.u32
    }
}

/// A kept array and when it was given back.
#[doc(hidden)]
pub struct Kept<T> {
    buf: Vec<T>,
    since: Instant,
}

/// The kept arrays by row type, and whether the thread that frees them runs.
#[doc(hidden)]
#[derive(Default)]
pub struct Shelves {
    f32: Vec<Kept<[f32; 3]>>,
    u32: Vec<Kept<[u32; 3]>>,
    bytes: usize,
    /// The process whose reaper thread runs (0: none; a forked child has none).
    reaper: u32,
}

impl Shelves {
    /// Takes out the arrays kept since before `cutoff` (all with `None`), oldest first.
    fn expire(&mut self, cutoff: Option<Instant>) -> Vec<Box<dyn Send>> {
        let mut out = Vec::new();
        self.expire_from::<[f32; 3]>(cutoff, &mut out);
        self.expire_from::<[u32; 3]>(cutoff, &mut out);
        out
    }

    /// [`Shelves::expire`] on the shelf of `T`.
    fn expire_from<T: Row>(&mut self, cutoff: Option<Instant>, out: &mut Vec<Box<dyn Send>>) {
        let old: Vec<Kept<T>> = T::shelf(self)
            .extract_if(.., |k| cutoff.is_none_or(|c| k.since <= c))
            .collect();
        for k in old {
            self.bytes -= bytes(&k.buf);
            out.push(Box::new(k.buf));
        }
    }

    /// Takes out entry `i` of the shelf of `T`.
    fn take_out<T: Row>(&mut self, i: usize) -> Vec<T> {
        let buf = T::shelf(self).remove(i).buf;
        self.bytes -= bytes(&buf);
        buf
    }

    /// Takes out the oldest array.
    fn pop_oldest(&mut self) -> Option<Box<dyn Send>> {
        let f = self.f32.first().map(|k| k.since);
        let u = self.u32.first().map(|k| k.since);
        Some(match (f, u) {
            (None, None) => return None,
            (Some(a), b) if b.is_none_or(|b| a <= b) => Box::new(self.take_out::<[f32; 3]>(0)),
            _ => Box::new(self.take_out::<[u32; 3]>(0)),
        })
    }

    fn oldest(&self) -> Option<Instant> {
        let f = self.f32.first().map(|k| k.since);
        let u = self.u32.first().map(|k| k.since);
        f.into_iter().chain(u).min()
    }
}

/// Shelves of kept arrays, with their lock and the wake-up of their reaper thread.
pub(crate) struct Store {
    shelves: Mutex<Shelves>,
    wake: Condvar,
}

/// The process's shelves.
static STORE: Store = Store::new();

fn bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

/// An empty array with room for at least `want` rows: the smallest kept one that is large
/// enough but not more than twice that (a larger one would hold its pages for a smaller
/// mesh), else the largest smaller one grown (a large allocation grows in place: its pages
/// stay), else a new one (with huge pages asked for, see [`super::advise_huge_pages`]).
pub fn take<T: Row>(want: usize) -> Vec<T> {
    STORE.take(want)
}

/// The largest kept array of at most `max_bytes`, emptied, if there is one.
pub fn take_kept<T: Row>(max_bytes: usize) -> Option<Vec<T>> {
    STORE.take_kept(max_bytes)
}

/// Keeps `buf` (contents dropped, capacity kept) for the next [`take`], if it is large enough;
/// the oldest arrays make room past [`max_bytes`]. From [`LAZY_FREE_BYTES`] on, its pages are
/// marked free to reclaim (`MADV_FREE`): under memory pressure the kernel takes them back at
/// once; else they stay mapped, and writing them again costs no page fault.
pub fn give<T: Row>(buf: Vec<T>) {
    STORE.give(buf);
}

/// The bytes kept now.
pub fn kept_bytes() -> usize {
    STORE.kept_bytes()
}

/// Frees everything kept now.
pub fn release() {
    STORE.release();
}

impl Store {
    /// Empty shelves, with no reaper yet.
    pub(crate) const fn new() -> Self {
        Store {
            shelves: Mutex::new(Shelves {
                f32: Vec::new(),
                u32: Vec::new(),
                bytes: 0,
                reaper: 0,
            }),
            wake: Condvar::new(),
        }
    }

    /// [`take`] from these shelves.
    pub(crate) fn take<T: Row>(&self, want: usize) -> Vec<T> {
        let kept = self.shelves.lock().ok().and_then(|mut s| {
            let shelf = T::shelf(&mut s);
            let cap = |i: usize| shelf[i].buf.capacity();
            let fit = (0..shelf.len())
                .filter(|&i| cap(i) >= want && cap(i) / 2 <= want)
                .min_by_key(|&i| cap(i))
                .or_else(|| {
                    (0..shelf.len())
                        .filter(|&i| cap(i) < want)
                        .max_by_key(|&i| cap(i))
                })?;
            Some(s.take_out(fit))
        });
        if let Some(mut v) = kept {
            v.reserve(want);
            v
        } else {
            let v = Vec::with_capacity(want);
            super::advise_huge_pages(&v);
            v
        }
    }

    /// [`take_kept`] from these shelves.
    pub(crate) fn take_kept<T: Row>(&self, max_bytes: usize) -> Option<Vec<T>> {
        let mut s = self.shelves.lock().ok()?;
        let shelf = T::shelf(&mut s);
        let i = (0..shelf.len())
            .filter(|&i| bytes(&shelf[i].buf) <= max_bytes)
            .max_by_key(|&i| shelf[i].buf.capacity())?;
        Some(s.take_out(i))
    }

    /// [`give`] to these shelves (their reaper thread started when it does not run).
    pub(crate) fn give<T: Row>(&'static self, mut buf: Vec<T>) {
        let size = bytes(&buf);
        let max = max_bytes();
        if !(MIN_BYTES..=max).contains(&size) {
            return;
        }
        buf.clear();
        if size >= LAZY_FREE_BYTES {
            lazy_free(&buf);
        }
        let mut freed = Vec::new();
        {
            let Ok(mut s) = self.shelves.lock() else {
                return;
            };
            while s.bytes + size > max {
                match s.pop_oldest() {
                    Some(b) => freed.push(b),
                    None => break,
                }
            }
            s.bytes += size;
            T::shelf(&mut s).push(Kept {
                buf,
                since: Instant::now(),
            });
            let pid = std::process::id();
            if s.reaper != pid {
                let spawned = std::thread::Builder::new()
                    .name("misc3d-reuse".into())
                    .spawn(|| self.reap())
                    .is_ok();
                s.reaper = if spawned { pid } else { 0 };
            }
            self.wake.notify_one();
        }
        // Freed outside the lock.
        drop(freed);
    }

    /// The thread that frees what was kept longer than [`KEEP`]; it ends when nothing is kept.
    fn reap(&self) {
        let Ok(mut s) = self.shelves.lock() else {
            return;
        };
        loop {
            let now = Instant::now();
            let old = s.expire(now.checked_sub(KEEP));
            if !old.is_empty() {
                drop(s);
                drop(old);
                s = match self.shelves.lock() {
                    Ok(s) => s,
                    Err(_) => return,
                };
                continue;
            }
            let Some(first) = s.oldest() else {
                s.reaper = 0;
                return;
            };
            let wait = (first + KEEP).saturating_duration_since(now);
            s = match self.wake.wait_timeout(s, wait) {
                Ok((s, _)) => s,
                Err(_) => return,
            };
        }
    }

    /// The bytes kept on these shelves now.
    pub(crate) fn kept_bytes(&self) -> usize {
        self.shelves.lock().map_or(0, |s| s.bytes)
    }

    /// Frees everything kept on these shelves now.
    pub(crate) fn release(&self) {
        let old = self.shelves.lock().map(|mut s| s.expire(None));
        drop(old);
    }
}

/// Marks the whole pages inside `v`'s allocation as free to reclaim; its contents are no
/// longer needed (`v` is empty). Best effort: nothing changes where the call fails.
fn lazy_free<T>(v: &Vec<T>) {
    #[cfg(target_os = "linux")]
    {
        const PAGE: usize = 4096;
        let at = v.as_ptr() as usize;
        // Only pages wholly inside the buffer: the allocator's header before it and whatever
        // follows it keep their contents.
        let (start, end) = (at.next_multiple_of(PAGE), (at + bytes(v)) & !(PAGE - 1));
        if end > start {
            #[allow(unsafe_code)]
            // SAFETY: `madvise(MADV_FREE)` lets the kernel drop the contents of these pages
            // (they then read as zeros); they lie wholly inside `v`'s allocation, which is
            // empty and is written before it is read again (a `Vec` reads only below its
            // length). The mapping stays valid; a failure (an error return) is harmless.
            unsafe {
                libc::madvise(start as *mut libc::c_void, end - start, libc::MADV_FREE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

#[cfg(test)]
mod tests {
    use super::*;

    // Shelves of this test's own: the process's are shared with every test that contours
    // (a chunk buffer takes a kept array), so their bytes are not this test's to count.
    static SHELVES: Store = Store::new();

    #[test]
    fn keeps_large_arrays_and_frees_them() {
        let give = |v| SHELVES.give::<[f32; 3]>(v);
        let give_faces = |v| SHELVES.give::<[u32; 3]>(v);
        let kept_bytes = || SHELVES.kept_bytes();
        assert!((MIN_BYTES..=MAX_BYTES).contains(&max_bytes()));
        SHELVES.release();
        // Too small: not kept.
        give_faces(Vec::<[u32; 3]>::with_capacity(1000));
        assert_eq!(kept_bytes(), 0);
        let rows = (MIN_BYTES / 12) + 1;
        let v: Vec<[f32; 3]> = vec![[1.0; 3]; rows];
        let at = v.as_ptr();
        give(v);
        assert_eq!(kept_bytes(), rows * 12);
        // A much smaller want does not take it.
        let w: Vec<[f32; 3]> = SHELVES.take(rows / 3);
        assert_ne!(w.as_ptr(), at);
        assert_eq!(kept_bytes(), rows * 12);
        drop(w);
        // A smaller want takes the kept array back, emptied; it holds what is written again.
        let mut w: Vec<[f32; 3]> = SHELVES.take(rows * 2 / 3);
        assert_eq!((w.as_ptr(), w.len()), (at, 0));
        w.extend((0..rows).map(|i| [i as f32; 3]));
        assert!(w.iter().enumerate().all(|(i, r)| *r == [i as f32; 3]));
        w.clear();
        assert!(w.capacity() >= rows);
        assert_eq!(kept_bytes(), 0);
        // A larger want grows the largest kept array.
        give(w);
        let w: Vec<[f32; 3]> = SHELVES.take(rows * 2);
        assert!(w.capacity() >= rows * 2 && w.is_empty());
        assert_eq!(kept_bytes(), 0);
        // Face arrays are kept apart from vertex arrays.
        give(w);
        assert!(SHELVES.take_kept::<[u32; 3]>(usize::MAX).is_none());
        assert!(
            SHELVES.take_kept::<[f32; 3]>(rows * 12).is_none(),
            "too large"
        );
        let f: Vec<[u32; 3]> = SHELVES.take(10);
        assert_eq!(f.capacity(), 10);
        assert!(kept_bytes() >= rows * 24);
        // Past the limit the oldest make room.
        let big = max_bytes() / 12 / 2 + 1;
        give_faces(Vec::<[u32; 3]>::with_capacity(big));
        give_faces(Vec::<[u32; 3]>::with_capacity(big));
        assert!(kept_bytes() <= max_bytes());
        assert_eq!(kept_bytes(), big * 12);
        SHELVES.release();
        assert_eq!(kept_bytes(), 0);
        // The reaper frees what is kept past KEEP.
        give_faces(Vec::<[u32; 3]>::with_capacity(rows));
        assert_eq!(kept_bytes(), rows * 12);
        let t = Instant::now();
        while kept_bytes() != 0 && t.elapsed() < KEEP * 3 {
            std::thread::sleep(Duration::from_millis(50));
        }
        assert_eq!(kept_bytes(), 0, "freed by the reaper");
        assert!(t.elapsed() >= KEEP.saturating_sub(Duration::from_millis(100)));
    }
}
