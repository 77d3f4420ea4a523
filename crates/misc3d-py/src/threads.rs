//! Where misc3d's worker threads run: each native call first spreads them over the CPUs
//! ([`spread`], on Linux, unless `MISC3D_SPREAD_THREADS=0`), and `MISC3D_PIN_THREADS=1` pins
//! them instead ([`configure`]).
//!
//! On shared virtual machines the scheduler sometimes wakes both of rayon's workers on the CPU
//! of the thread that called in, after that thread has been busy (a garbage collection, other
//! Python work), and leaves the other CPU idle for the first milliseconds of a call; spreading
//! the workers at the start of a call avoids that (the figures are in `benches/` and in git's
//! history of this file). Pinning is not the default: pinned threads cannot move away from a
//! CPU that another busy thread or process shares.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::OnceLock;
use std::time::Instant;

/// Whether the workers are pinned ([`configure`]).
static PINNED: AtomicBool = AtomicBool::new(false);

/// Pins worker `i` of rayon's global pool to the `i`-th CPU this process may use, when
/// `MISC3D_PIN_THREADS=1` and the pool rayon would build by default (`RAYON_NUM_THREADS`, else
/// `std::thread::available_parallelism`, which counts CPU quotas too) has one worker per such
/// CPU, more than one; otherwise the pool is left to rayon. Returns the number of workers
/// pinned (0 when not pinning). Runs at the module's initialisation, before any parallel work.
pub(crate) fn configure() -> usize {
    if std::env::var("MISC3D_PIN_THREADS").map_or(true, |v| v.trim() != "1") {
        return 0;
    }
    let cores = core_affinity::get_core_ids().unwrap_or_default();
    let n = cores.len();
    let wanted = std::env::var("RAYON_NUM_THREADS")
        .ok()
        .and_then(|v| v.trim().parse::<usize>().ok())
        .filter(|&k| k > 0)
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |k| k.get()));
    if n < 2 || wanted != n {
        return 0;
    }
    let built = rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .start_handler(move |i| {
            core_affinity::set_for_current(cores[i % n]);
        })
        .build_global();
    if built.is_ok() {
        PINNED.store(true, Ordering::Relaxed);
        n
    } else {
        0
    }
}

/// Whether [`spread`] moves the workers: on Linux, when they are not pinned, unless
/// `MISC3D_SPREAD_THREADS=0`. Read once.
pub(crate) fn spreads() -> bool {
    static ON: OnceLock<bool> = OnceLock::new();
    *ON.get_or_init(|| {
        cfg!(target_os = "linux")
            && !PINNED.load(Ordering::Relaxed)
            && std::env::var("MISC3D_SPREAD_THREADS").map_or(true, |v| v.trim() != "0")
    })
}

/// The time base of [`LAST_END`].
fn epoch() -> Instant {
    static T0: OnceLock<Instant> = OnceLock::new();
    *T0.get_or_init(Instant::now)
}

/// When the last native call ended, in µs after [`epoch`] (0: none yet).
static LAST_END: AtomicU64 = AtomicU64::new(0);

/// Workers busy until less than this long ago are left where they run (µs).
const IDLE_US: u64 = 2_000;

/// At the start of a native call, moves worker `i` of rayon's pool to the `i`-th CPU it may
/// use and lets it go again at once (its own set of CPUs restored), when the pool has two
/// workers or more and has been idle for [`IDLE_US`].
///
/// Linux often wakes idle workers onto one CPU: after the calling thread has been busy, both
/// of a 2-CPU machine's workers can run on one CPU until the load balancer moves one. Moving
/// each worker once to its own CPU (waking them without moving them does not help) costs one
/// broadcast to the workers, and only after an idle spell. A worker is steered only as its
/// work starts, so it can still move away from a CPU that something else keeps busy, which a
/// pinned one cannot.
pub(crate) fn spread() {
    if !spreads() || rayon::current_num_threads() < 2 {
        return;
    }
    let last = LAST_END.load(Ordering::Relaxed);
    let now = epoch().elapsed().as_micros() as u64;
    if last != 0 && now.saturating_sub(last) < IDLE_US {
        return;
    }
    rayon::broadcast(|ctx| steer(ctx.index()));
}

/// Records the end of a native call (see [`spread`]).
pub(crate) fn done() {
    if spreads() {
        LAST_END.store(
            epoch().elapsed().as_micros().max(1) as u64,
            Ordering::Relaxed,
        );
    }
}

/// Moves the calling thread to the `i`-th CPU of its set (modulo its size), then restores the
/// set. Best effort: a failed call leaves the thread as it was.
#[cfg(target_os = "linux")]
fn steer(i: usize) {
    use nix::sched::{sched_getaffinity, sched_setaffinity, CpuSet};
    use nix::unistd::Pid;
    let me = Pid::from_raw(0);
    let Ok(set) = sched_getaffinity(me) else {
        return;
    };
    let cpus: Vec<usize> = (0..CpuSet::count())
        .filter(|&c| set.is_set(c).unwrap_or(false))
        .collect();
    if cpus.len() < 2 {
        return;
    }
    let mut one = CpuSet::new();
    if one.set(cpus[i % cpus.len()]).is_ok() && sched_setaffinity(me, &one).is_ok() {
        let _ = sched_setaffinity(me, &set);
    }
}

#[cfg(not(target_os = "linux"))]
fn steer(_: usize) {}
