//! The panel's straight-alpha RGBA8 [`Picture`]: blending, and nearest-neighbour blits of
//! painted planes.

use super::layout::Rect;

/// Composites `top` (straight alpha, scaled by `alpha`) over `bottom` (straight alpha).
#[inline]
pub(super) fn over(top: [f64; 4], alpha: f64, bottom: [f64; 4]) -> [f64; 4] {
    let at = top[3] * alpha;
    let ab = bottom[3];
    let ao = at + ab * (1.0 - at);
    if ao <= 0.0 {
        return [0.0; 4];
    }
    let mut o = [0.0; 4];
    for c in 0..3 {
        o[c] = (top[c] * at + bottom[c] * ab * (1.0 - at)) / ao;
    }
    o[3] = ao;
    o
}

/// A straight-alpha RGBA8 picture, row-major, top row first.
#[derive(Debug, Clone, PartialEq)]
pub struct Picture {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height * 4` bytes.
    pub rgba: Vec<u8>,
}

impl Picture {
    /// A picture filled with `bg`.
    pub fn new(width: u32, height: u32, bg: [f64; 4]) -> Self {
        let px = to_u8(bg);
        let mut rgba = Vec::with_capacity(width as usize * height as usize * 4);
        for _ in 0..width as usize * height as usize {
            rgba.extend_from_slice(&px);
        }
        Picture {
            width,
            height,
            rgba,
        }
    }

    /// Blends `c` (straight alpha, times `cover`) over pixel `(x, y)`; outside is ignored.
    pub fn blend(&mut self, x: i64, y: i64, c: [f64; 4], cover: f64) {
        if x < 0 || y < 0 || x >= i64::from(self.width) || y >= i64::from(self.height) {
            return;
        }
        let n = (y as usize * self.width as usize + x as usize) * 4;
        let p = &mut self.rgba[n..n + 4];
        let bottom = [0, 1, 2, 3].map(|i| f64::from(p[i]) / 255.0);
        p.copy_from_slice(&to_u8(over(c, cover, bottom)));
    }
}

fn to_u8(c: [f64; 4]) -> [u8; 4] {
    c.map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8)
}

/// Paints `colors` (a `w x h` row-major grid) into `rect` of `pic`, nearest neighbour.
pub fn blit(pic: &mut Picture, rect: Rect, colors: &[[f64; 4]], w: usize, h: usize) {
    let (x0, y0) = (rect.x as i64, rect.y as i64);
    let (rw, rh) = (rect.w as i64, rect.h as i64);
    let opaque: Vec<Option<[u8; 4]>> = colors
        .iter()
        .map(|c| (c[3] >= 1.0).then(|| to_u8(*c)))
        .collect();
    let cols: Vec<usize> = (0..rw)
        .map(|px| ((((px as f64 + 0.5) / rw as f64) * w as f64) as usize).min(w - 1))
        .collect();
    let (pw, ph) = (i64::from(pic.width), i64::from(pic.height));
    for py in 0..rh {
        let y = y0 + py;
        if y < 0 || y >= ph {
            continue;
        }
        let row = ((((py as f64 + 0.5) / rh as f64) * h as f64) as usize).min(h - 1);
        for (px, &col) in cols.iter().enumerate() {
            let x = x0 + px as i64;
            if x < 0 || x >= pw {
                continue;
            }
            let n = row * w + col;
            match opaque[n] {
                Some(c) => {
                    let o = (y as usize * pic.width as usize + x as usize) * 4;
                    pic.rgba[o..o + 4].copy_from_slice(&c);
                }
                None if colors[n][3] > 0.0 => pic.blend(x, y, colors[n], 1.0),
                None => {}
            }
        }
    }
}
