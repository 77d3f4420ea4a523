//! `image3d`'s selection: the grid points whose values fall into a colour bin, jittered
//! reproducibly when asked.

use rand_core::{Rng, SeedableRng};
use rayon::prelude::*;

use super::bins::Bins;
use super::voxels::{par_scan, Voxels};
use crate::error::{Error, Result};
use crate::grid::check_grid;

/// The points `image3d` draws: grid positions whose values fall into a bin, with that bin.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct VolumePoints {
    /// Point coordinates (jittered when asked), x fastest (R's `which()` order).
    pub positions: Vec<[f64; 3]>,
    /// The colour/alpha index of each point.
    pub bins: Vec<u32>,
}

/// R's `jitter()` amount for a grid: a fifth of its smallest step (1/5 of 1 for one point).
fn jitter_amount(g: &[f64]) -> f64 {
    let d = g
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(f64::INFINITY, f64::min);
    if d.is_finite() {
        d / 5.0
    } else {
        0.2
    }
}

/// Selects the grid points of a 3D volume whose values fall into `bins` (misc3d's `image3d`).
///
/// `jitter = Some(seed)` adds uniform noise of a fifth of the smallest grid step per axis (R's
/// `jitter()` amount), from a PCG generator seeded with `seed`, so results are reproducible.
///
/// # Errors
/// `Error::Shape` for 4D data or grids of the wrong length; `Error::Value` for non-increasing
/// grids.
pub fn image3d_points(
    v: &dyn Voxels,
    x: &[f64],
    y: &[f64],
    z: &[f64],
    bins: &Bins,
    jitter: Option<u64>,
) -> Result<VolumePoints> {
    let [nx, ny, nz, _] = v.dims();
    if v.is_4d() {
        return Err(Error::shape("v", "expected a 3D array, got a 4D one"));
    }
    check_grid(x, nx, "x")?;
    check_grid(y, ny, "y")?;
    check_grid(z, nz, "z")?;
    // scan in memory order, then put the points in R's which() order (x fastest)
    let parts = par_scan(
        v,
        0,
        |acc: &mut Vec<(u64, u32)>, [i, j, k], x| {
            if let Some(b) = bins.index(x) {
                acc.push((((k * ny + j) * nx + i) as u64, b as u32));
            }
        },
        Vec::new,
    );
    let mut sel: Vec<(u64, u32)> = parts.concat();
    if v.memory_order() != [2, 1, 0] {
        sel.par_sort_unstable_by_key(|p| p.0);
    }
    let (nxy, nx64) = ((nx * ny) as u64, nx as u64);
    let mut out = VolumePoints {
        positions: sel
            .par_iter()
            .map(|&(key, _)| {
                let (k, r) = ((key / nxy) as usize, key % nxy);
                let (j, i) = ((r / nx64) as usize, (r % nx64) as usize);
                [x[i], y[j], z[k]]
            })
            .collect(),
        bins: sel.iter().map(|p| p.1).collect(),
    };
    if let Some(seed) = jitter {
        let amount = [jitter_amount(x), jitter_amount(y), jitter_amount(z)];
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        for p in &mut out.positions {
            for a in 0..3 {
                // uniform in [-amount, amount), 53 random bits
                let u = (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
                p[a] += amount[a] * (2.0 * u - 1.0);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::testing::grid_volume;
    use crate::volume::Strided;

    #[test]
    fn image3d_selects_and_jitters() {
        let n = 6;
        let d = grid_volume(n, |i, j, k| (i + j + k) as f64);
        let v = Strided::c_order(&d, &[n, n, n]).unwrap();
        let g: Vec<f64> = (0..n).map(|i| i as f64).collect();
        let bins = Bins::uniform((10.0, 15.0), 5, "vlim").unwrap();
        let p = image3d_points(&v, &g, &g, &g, &bins, None).unwrap();
        let expected = d.iter().filter(|&&x| (10.0..=15.0).contains(&x)).count();
        assert_eq!(p.positions.len(), expected);
        for (pos, &b) in p.positions.iter().zip(&p.bins) {
            let s = pos[0] + pos[1] + pos[2];
            assert_eq!(bins.index(s), Some(b as usize));
        }
        // x fastest order
        assert!(p.positions[0][2] <= p.positions[p.positions.len() - 1][2]);
        let j1 = image3d_points(&v, &g, &g, &g, &bins, Some(7)).unwrap();
        let j2 = image3d_points(&v, &g, &g, &g, &bins, Some(7)).unwrap();
        assert_eq!(j1, j2);
        let mut moved = 0;
        for (a, b) in j1.positions.iter().zip(&p.positions) {
            for ax in 0..3 {
                assert!((a[ax] - b[ax]).abs() <= 0.2);
                moved += usize::from(a[ax] != b[ax]);
            }
        }
        assert!(moved > 0);
        assert!(image3d_points(&v, &g[..3], &g, &g, &bins, None).is_err());
    }
}
