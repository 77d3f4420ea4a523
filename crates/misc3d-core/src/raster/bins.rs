//! Binning primitives by band and slot, chunk by chunk, in drawing order.

use rayon::prelude::*;

/// Primitives (numbered `0..n`) binned by band and slot, in chunks: for each chunk, a copy of
/// each primitive per band it meets, grouped by band, then by slot (a stable counting sort),
/// so a band reads a slot's primitives from memory in order, chunk by chunk, in drawing order.
/// The triangles' slots are depth buckets and [`TRANSLUCENT`], the discs' opaque and
/// translucent. (Sorted here, while a chunk's primitives are in the cache: a counting sort of
/// each band's copies afterwards would move every triangle once more.)
pub(super) struct Bins<T> {
    nslot: usize,
    chunks: Vec<Chunk<T>>,
}

/// One chunk's copies: with `l = b * nslot + q`, band `b`'s slot `q` is
/// `items[start[l]..start[l + 1]]`.
struct Chunk<T> {
    items: Vec<T>,
    start: Vec<u32>,
}

/// A chunk's primitives while binning, each with its lists (see [`Staged::push`]).
pub(super) struct Staged<T> {
    nslot: usize,
    items: Vec<T>,
    lists: Vec<[u32; 2]>,
}

impl<T> Staged<T> {
    /// Stages `t` for slot `slot` of bands `b0..=b1`.
    #[inline(always)]
    pub(super) fn push(&mut self, t: T, slot: u8, (b0, b1): (usize, usize)) {
        self.items.push(t);
        let l0 = b0 * self.nslot + slot as usize;
        self.lists
            .push([l0 as u32, (l0 + (b1 - b0 + 1) * self.nslot) as u32]);
    }
}

impl<T: Copy + Send + Sync> Bins<T> {
    /// `fill(g0, g1, staged)` pushes primitives `g0..g1` that are drawn, in order, with their
    /// slots (below `nslot`) and bands (below `nb`).
    pub(super) fn new(
        nb: usize,
        nslot: usize,
        n: usize,
        fill: impl Fn(u32, u32, &mut Staged<T>) + Sync,
    ) -> Self {
        // (fewer than 2^16 per chunk: `u16` places below)
        const CHUNK: usize = 1 << 13;
        let chunks = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (g0, g1) = (c * CHUNK, n.min((c + 1) * CHUNK));
                let mut st = Staged {
                    nslot,
                    items: Vec::with_capacity(g1 - g0),
                    lists: Vec::with_capacity(g1 - g0),
                };
                fill(g0 as u32, g1 as u32, &mut st);
                // Each primitive's lists `l0, l0 + nslot, ..` below `l1` (plain loops: an
                // iterator here ran 2% more instructions per picture).
                let mut start = vec![0u32; nb * nslot + 1];
                for &[l0, l1] in &st.lists {
                    let mut l = l0 as usize;
                    while l < l1 as usize {
                        start[l + 1] += 1;
                        l += nslot;
                    }
                }
                for i in 0..nb * nslot {
                    start[i + 1] += start[i];
                }
                // Which primitive goes to each place, then the copies in the places' order
                // (as fast as writing each copy to its place, and no unsafe code for an
                // uninitialised buffer).
                let mut next = start.clone();
                let mut src = vec![0u16; start[nb * nslot] as usize];
                for (i, &[l0, l1]) in st.lists.iter().enumerate() {
                    let mut l = l0 as usize;
                    while l < l1 as usize {
                        src[next[l] as usize] = i as u16;
                        next[l] += 1;
                        l += nslot;
                    }
                }
                let items = src.iter().map(|&i| st.items[i as usize]).collect();
                Chunk { items, start }
            })
            .collect();
        Bins { nslot, chunks }
    }

    /// Band `b`'s primitives of slot `q`, chunk by chunk.
    #[inline(always)]
    pub(super) fn slot(&self, b: usize, q: u8) -> impl Iterator<Item = &[T]> + '_ {
        let l = b * self.nslot + q as usize;
        self.chunks
            .iter()
            .map(move |c| &c.items[c.start[l] as usize..c.start[l + 1] as usize])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_keep_drawing_order_per_band_and_slot() {
        // Primitives over several chunks, some in more than one band, some not drawn.
        let (nb, nslot, n) = (5, 3, 20_000u32);
        let place = |g: u32| {
            let h = g.wrapping_mul(2_654_435_761);
            let b0 = (h >> 8) as usize % nb;
            let b1 = (b0 + (h >> 16) as usize % 3).min(nb - 1);
            (!h.is_multiple_of(7)).then_some(((h >> 4) as u8 % nslot as u8, (b0, b1)))
        };
        let bins = Bins::new(nb, nslot, n as usize, |g0, g1, st| {
            for g in g0..g1 {
                if let Some((q, rows)) = place(g) {
                    st.push(g, q, rows);
                }
            }
        });
        assert!(bins.chunks.len() > 1);
        for b in 0..nb {
            for q in 0..nslot as u8 {
                let got: Vec<u32> = bins.slot(b, q).flatten().copied().collect();
                let want: Vec<u32> = (0..n)
                    .filter(|&g| matches!(place(g), Some((p, (b0, b1))) if p == q && (b0..=b1).contains(&b)))
                    .collect();
                assert!(!want.is_empty());
                assert_eq!(got, want, "band {b} slot {q}");
            }
        }
    }
}
