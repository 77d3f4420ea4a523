//! Opt-in pinning of misc3d's worker threads (`MISC3D_PIN_THREADS=1`).
//!
//! On shared virtual machines the scheduler sometimes wakes both of rayon's workers on the CPU
//! of the thread that called in, after that thread has been busy (a garbage collection, other
//! Python work), and leaves the other CPU idle for several milliseconds. Measured on the 2-CPU
//! benchmark machine, 251k-triangle picture after a `gc.collect()` in a process with
//! matplotlib loaded, 15 calls: 20.2-38.4 ms, median 23.5 ms, unpinned; 20.3-20.9 ms pinned. Pinning
//! is not the default: pinned threads cannot move away from a CPU that another busy thread or
//! process shares.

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
        n
    } else {
        0
    }
}
