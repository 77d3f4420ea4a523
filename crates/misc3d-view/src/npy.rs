//! A strict `.npy` reader for volumes (any numeric dtype, 3D or 4D, C or Fortran order).
//!
//! Written here rather than taken from a crate because every bad input must give a clear
//! message and never a panic or an allocation larger than the file justifies: the header is
//! capped, the element count is overflow-checked and compared with the bytes actually present
//! before anything is allocated. Fuzzed by `tests/npy.rs` (proptest).

use std::io::Read;
use std::path::Path;

/// A volume `v[x, y, z]` (and frames `t` for 4D input), stored as f32 with z fastest
/// (C order of shape `(nx, ny, nz)`), frames one after another.
#[derive(Clone, Debug, PartialEq)]
pub struct Volume {
    /// `(nx, ny, nz)`.
    pub dims: [usize; 3],
    /// Number of frames (1 for a 3D array).
    pub frames: usize,
    /// `frames * nx * ny * nz` values.
    pub data: Vec<f32>,
}

impl Volume {
    /// The values of frame `t`.
    pub fn frame(&self, t: usize) -> &[f32] {
        let n = self.dims.iter().product::<usize>();
        &self.data[t * n..(t + 1) * n]
    }

    /// `(min, max)` of the finite values of frame `t` (`(0, 1)` if none).
    pub fn range(&self, t: usize) -> (f32, f32) {
        let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
        for &v in self.frame(t) {
            if v.is_finite() {
                lo = lo.min(v);
                hi = hi.max(v);
            }
        }
        if lo > hi {
            (0.0, 1.0)
        } else {
            (lo, hi)
        }
    }
}

/// Largest header accepted (numpy writes far smaller ones).
const MAX_HEADER: usize = 1 << 20;

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Bool,
    Int,
    Uint,
    Float,
}

/// Reads a `.npy` file.
pub fn load(path: &Path) -> Result<Volume, String> {
    let f =
        std::fs::File::open(path).map_err(|e| format!("{}: cannot open: {e}", path.display()))?;
    let len = f.metadata().map(|m| m.len()).unwrap_or(u64::MAX);
    // read no more than the file's size (a growing file is cut off there)
    let mut bytes = Vec::new();
    f.take(len)
        .read_to_end(&mut bytes)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    parse(&bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// Parses the bytes of a `.npy` file.
pub fn parse(bytes: &[u8]) -> Result<Volume, String> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err("not a .npy file (bad magic)".into());
    }
    let major = bytes[6];
    let (hlen, start) = match major {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 => {
            if bytes.len() < 12 {
                return Err("truncated header".into());
            }
            (
                u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
                12,
            )
        }
        v => return Err(format!("unsupported .npy version {v}")),
    };
    if hlen > MAX_HEADER {
        return Err(format!("header of {hlen} bytes is too large"));
    }
    let end = start + hlen;
    if bytes.len() < end {
        return Err(format!(
            "truncated header: {hlen} bytes claimed, {} present",
            bytes.len() - start
        ));
    }
    let header =
        std::str::from_utf8(&bytes[start..end]).map_err(|_| "header is not text".to_string())?;
    let descr = dict_value(header, "descr").ok_or("header has no 'descr'")?;
    let descr = descr.trim_matches(|c| c == '\'' || c == '"');
    let fortran =
        match dict_value(header, "fortran_order").ok_or("header has no 'fortran_order'")? {
            "True" => true,
            "False" => false,
            v => return Err(format!("bad fortran_order {v:?}")),
        };
    let shape_s = dict_value(header, "shape").ok_or("header has no 'shape'")?;
    let shape = parse_shape(shape_s)?;
    let (kind, size, big) = parse_descr(descr)?;
    if !(shape.len() == 3 || shape.len() == 4) {
        return Err(format!("expected a 3D or 4D array, got shape {shape:?}"));
    }
    if shape.iter().take(3).any(|&d| d < 2) {
        return Err(format!(
            "each of the first three dimensions needs at least 2 points, got shape {shape:?}"
        ));
    }
    let count = shape
        .iter()
        .try_fold(1usize, |a, &d| a.checked_mul(d))
        .ok_or_else(|| format!("shape {shape:?} is too large"))?;
    let nbytes = count
        .checked_mul(size)
        .ok_or_else(|| format!("shape {shape:?} is too large"))?;
    let body = &bytes[end..];
    if body.len() < nbytes {
        return Err(format!(
            "truncated data: shape {shape:?} of {descr} needs {nbytes} bytes, the file holds {}",
            body.len()
        ));
    }
    let body = &body[..nbytes];
    let value = |i: usize| -> f32 { decode(&body[i * size..(i + 1) * size], kind, size, big) };
    let (nx, ny, nz) = (shape[0], shape[1], shape[2]);
    let nt = if shape.len() == 4 { shape[3] } else { 1 };
    let n3 = nx * ny * nz;
    let mut data = Vec::with_capacity(count);
    for t in 0..nt {
        for x in 0..nx {
            for y in 0..ny {
                for z in 0..nz {
                    let idx = if fortran {
                        x + nx * (y + ny * (z + nz * t))
                    } else {
                        ((x * ny + y) * nz + z) * nt + t
                    };
                    data.push(value(idx));
                }
            }
        }
    }
    debug_assert_eq!(data.len(), n3 * nt);
    Ok(Volume {
        dims: [nx, ny, nz],
        frames: nt,
        data,
    })
}

/// The raw text of `key`'s value in numpy's header dict.
fn dict_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let pats = [format!("'{key}'"), format!("\"{key}\"")];
    let pos = pats
        .iter()
        .find_map(|p| header.find(p.as_str()).map(|i| i + p.len()))?;
    let rest = header[pos..].trim_start().strip_prefix(':')?.trim_start();
    let end = if rest.starts_with('(') {
        rest.find(')')? + 1
    } else if let Some(q) = rest.chars().next().filter(|c| *c == '\'' || *c == '"') {
        rest[1..].find(q)? + 2
    } else {
        rest.find([',', '}']).unwrap_or(rest.len())
    };
    Some(rest[..end].trim())
}

fn parse_shape(s: &str) -> Result<Vec<usize>, String> {
    let inner = s
        .strip_prefix('(')
        .and_then(|s| s.strip_suffix(')'))
        .ok_or_else(|| format!("bad shape {s:?}"))?;
    inner
        .split(',')
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .map(|p| {
            p.parse::<usize>()
                .map_err(|_| format!("bad shape entry {p:?}"))
        })
        .collect()
}

fn parse_descr(d: &str) -> Result<(Kind, usize, bool), String> {
    let unsupported = || format!("unsupported dtype {d:?} (expected bool, int, uint or float)");
    let mut chars = d.chars();
    let first = chars.next().ok_or_else(unsupported)?;
    let (big, rest) = match first {
        '<' | '=' | '|' => (false, &d[1..]),
        '>' => (true, &d[1..]),
        _ => (false, d),
    };
    let kind = match rest.chars().next() {
        Some('b') => Kind::Bool,
        Some('i') => Kind::Int,
        Some('u') => Kind::Uint,
        Some('f') => Kind::Float,
        _ => return Err(unsupported()),
    };
    let size: usize = rest[1..].parse().map_err(|_| unsupported())?;
    let ok = match kind {
        Kind::Bool => size == 1,
        Kind::Int | Kind::Uint => matches!(size, 1 | 2 | 4 | 8),
        Kind::Float => matches!(size, 2 | 4 | 8),
    };
    if !ok {
        return Err(unsupported());
    }
    Ok((kind, size, big))
}

fn decode(b: &[u8], kind: Kind, size: usize, big: bool) -> f32 {
    let mut a = [0u8; 8];
    a[..size].copy_from_slice(b);
    if big {
        a[..size].reverse();
    }
    match (kind, size) {
        (Kind::Bool, _) => f32::from(u8::from(a[0] != 0)),
        (Kind::Uint, 1) => f32::from(a[0]),
        (Kind::Int, 1) => f32::from(a[0] as i8),
        (Kind::Uint, 2) => f32::from(u16::from_le_bytes([a[0], a[1]])),
        (Kind::Int, 2) => f32::from(i16::from_le_bytes([a[0], a[1]])),
        (Kind::Uint, 4) => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f32,
        (Kind::Int, 4) => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f32,
        (Kind::Uint, _) => u64::from_le_bytes(a) as f32,
        (Kind::Int, _) => i64::from_le_bytes(a) as f32,
        (Kind::Float, 2) => half_to_f32(u16::from_le_bytes([a[0], a[1]])),
        (Kind::Float, 4) => f32::from_le_bytes([a[0], a[1], a[2], a[3]]),
        (Kind::Float, _) => f64::from_le_bytes(a) as f32,
    }
}

/// IEEE 754 binary16 to f32.
fn half_to_f32(h: u16) -> f32 {
    let sign = if h & 0x8000 != 0 { -1.0 } else { 1.0 };
    let exp = i32::from((h >> 10) & 0x1f);
    let frac = f32::from(h & 0x3ff);
    sign * match exp {
        0 => frac * 2f32.powi(-24),
        31 if frac == 0.0 => f32::INFINITY,
        31 => f32::NAN,
        e => (1.0 + frac / 1024.0) * 2f32.powi(e - 15),
    }
}
