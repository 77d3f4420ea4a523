//! The bounding box: its 12 edges and tick marks at R's `pretty()` values, as a line list.

/// A vertex of the bounding-box line list.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BoxVertex {
    /// Position in data coordinates.
    pub p: [f32; 3],
    /// RGBA colour.
    pub color: [f32; 4],
}

/// R's `pretty()` in short: about `n` round tick values covering `[lo, hi]`.
pub fn pretty(lo: f32, hi: f32, n: usize) -> Vec<f32> {
    let span = hi - lo;
    if !span.is_finite() || span <= 0.0 {
        return vec![lo];
    }
    let raw = span / n.max(1) as f32;
    let mag = 10f32.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f32 * step).collect()
}

/// The 12 edges of the data box plus tick marks on three of its edges, as a line list.
pub fn bbox_lines(r: [[f32; 3]; 2]) -> Vec<BoxVertex> {
    let [lo, hi] = r;
    let black = [0.0, 0.0, 0.0, 1.0];
    let corner = |k: usize| {
        [
            if k & 1 == 0 { lo[0] } else { hi[0] },
            if k & 2 == 0 { lo[1] } else { hi[1] },
            if k & 4 == 0 { lo[2] } else { hi[2] },
        ]
    };
    let mut v = Vec::new();
    for a in 0..8usize {
        for bit in [1usize, 2, 4] {
            if a & bit == 0 {
                v.push(BoxVertex {
                    p: corner(a),
                    color: black,
                });
                v.push(BoxVertex {
                    p: corner(a | bit),
                    color: black,
                });
            }
        }
    }
    // ticks along the x edge at (y=lo, z=lo), the y edge at (x=lo, z=lo), the z edge at (x=lo, y=lo),
    // pointing outwards by 3 % of the perpendicular range
    for axis in 0..3 {
        let other = [(axis + 1) % 3, (axis + 2) % 3];
        for t in pretty(lo[axis], hi[axis], 5) {
            let mut p = lo;
            p[axis] = t;
            let mut q = p;
            q[other[0]] -= 0.03 * (hi[other[0]] - lo[other[0]]);
            v.push(BoxVertex { p, color: black });
            v.push(BoxVertex { p: q, color: black });
        }
    }
    v
}
