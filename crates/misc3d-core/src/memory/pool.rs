//! A process-wide pool of buffers kept between calls, within a byte budget.

use std::sync::Mutex;

/// A buffer a [`Pool`] keeps: its bytes count against the pool's budget.
pub(crate) trait Pooled: Send {
    /// The bytes of its buffers (their capacity).
    fn bytes(&self) -> usize;
}

/// Buffers kept for later calls, at most `max_bytes` of them in all. A poisoned lock keeps
/// nothing and gives nothing (the callers then allocate anew).
pub(crate) struct Pool<T> {
    kept: Mutex<Vec<T>>,
    max_bytes: usize,
}

impl<T: Pooled> Pool<T> {
    /// An empty pool of `max_bytes`.
    pub(crate) const fn new(max_bytes: usize) -> Self {
        Pool {
            kept: Mutex::new(Vec::new()),
            max_bytes,
        }
    }

    /// The buffer kept last, if any.
    pub(crate) fn pop(&self) -> Option<T> {
        self.kept.lock().ok().and_then(|mut kept| kept.pop())
    }

    /// A kept buffer that `fits`, if any.
    pub(crate) fn take(&self, fits: impl Fn(&T) -> bool) -> Option<T> {
        self.kept.lock().ok().and_then(|mut kept| {
            let at = kept.iter().position(fits)?;
            Some(kept.swap_remove(at))
        })
    }

    /// Keeps `x` if the budget has room for it, else hands it back.
    pub(crate) fn keep(&self, x: T) -> Result<(), T> {
        let Ok(mut kept) = self.kept.lock() else {
            return Err(x);
        };
        let total: usize = kept.iter().map(Pooled::bytes).sum();
        if total + x.bytes() > self.max_bytes {
            return Err(x);
        }
        kept.push(x);
        Ok(())
    }

    /// Keeps `x`, dropping the oldest kept buffers to stay within the budget (`x` itself is
    /// dropped when it alone is over it).
    pub(crate) fn keep_newest(&self, x: T) {
        let bytes = x.bytes();
        if bytes > self.max_bytes {
            return;
        }
        if let Ok(mut kept) = self.kept.lock() {
            let mut total = bytes + kept.iter().map(Pooled::bytes).sum::<usize>();
            while total > self.max_bytes && !kept.is_empty() {
                total -= kept.remove(0).bytes();
            }
            kept.push(x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{Pool, Pooled};

    struct Buf(usize);
    impl Pooled for Buf {
        fn bytes(&self) -> usize {
            self.0
        }
    }

    #[test]
    fn keeps_within_the_budget() {
        let pool = Pool::new(10);
        assert!(pool.keep(Buf(4)).is_ok());
        assert!(pool.keep(Buf(6)).is_ok());
        assert_eq!(pool.keep(Buf(1)).map_err(|b| b.0), Err(1), "full");
        assert_eq!(pool.pop().map(|b| b.0), Some(6), "the last kept first");
        // the oldest make room; one over the budget alone is not kept
        pool.keep_newest(Buf(5));
        pool.keep_newest(Buf(3));
        pool.keep_newest(Buf(11));
        assert_eq!(pool.take(|b| b.0 == 4).map(|b| b.0), None, "dropped");
        assert_eq!(pool.take(|b| b.0 == 3).map(|b| b.0), Some(3));
        assert_eq!(pool.pop().map(|b| b.0), Some(5));
        assert!(pool.pop().is_none());
    }
}
