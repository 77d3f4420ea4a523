//! Colours: R's 657 colour names (plus the CSS names R lacks), hex strings, and R's palettes
//! (`heat.colors`, `terrain.colors`, `topo.colors`, `rainbow`, `gray.colors`, `cm.colors`)
//! computed exactly as R computes them.

use std::collections::HashMap;
use std::sync::OnceLock;

use crate::error::{Error, Result};

/// An RGBA colour with channels in `[0, 1]`.
pub type Rgba = [f64; 4];

const R_COLORS: &str = include_str!("../data/r_colors.csv");

/// CSS colour names that R does not have (R's meaning wins for every shared name).
const CSS_EXTRA: [(&str, [u8; 3]); 9] = [
    ("aqua", [0x00, 0xFF, 0xFF]),
    ("crimson", [0xDC, 0x14, 0x3C]),
    ("fuchsia", [0xFF, 0x00, 0xFF]),
    ("indigo", [0x4B, 0x00, 0x82]),
    ("lime", [0x00, 0xFF, 0x00]),
    ("olive", [0x80, 0x80, 0x00]),
    ("rebeccapurple", [0x66, 0x33, 0x99]),
    ("silver", [0xC0, 0xC0, 0xC0]),
    ("teal", [0x00, 0x80, 0x80]),
];

fn table() -> &'static HashMap<String, [u8; 3]> {
    static T: OnceLock<HashMap<String, [u8; 3]>> = OnceLock::new();
    T.get_or_init(|| {
        let mut m = HashMap::with_capacity(700);
        for line in R_COLORS.lines().skip(1) {
            let parts: Vec<&str> = line.split(',').collect();
            if parts.len() != 4 {
                continue;
            }
            let name = parts[0].trim_matches('"').to_string();
            let c = [1, 2, 3].map(|i| parts[i].trim().parse::<u8>().unwrap_or(0));
            m.insert(name, c);
        }
        for (n, c) in CSS_EXTRA {
            m.entry(n.to_string()).or_insert(c);
        }
        m
    })
}

/// All known colour names (R's and the CSS extras), sorted.
pub fn color_names() -> Vec<&'static str> {
    let mut v: Vec<&str> = table().keys().map(String::as_str).collect();
    v.sort_unstable();
    v
}

fn hex_digit(b: u8) -> Option<u8> {
    (b as char).to_digit(16).map(|d| d as u8)
}

fn parse_hex(s: &str) -> Option<Rgba> {
    let h = s.strip_prefix('#')?.as_bytes();
    let byte = |i: usize| Some(hex_digit(h[i])? * 16 + hex_digit(h[i + 1])?);
    let nib = |i: usize| Some(hex_digit(h[i])? * 17);
    let (r, g, b, a) = match h.len() {
        8 => (byte(0)?, byte(2)?, byte(4)?, byte(6)?),
        6 => (byte(0)?, byte(2)?, byte(4)?, 255),
        4 => (nib(0)?, nib(1)?, nib(2)?, nib(3)?),
        3 => (nib(0)?, nib(1)?, nib(2)?, 255),
        _ => return None,
    };
    Some([r, g, b, a].map(|c| f64::from(c) / 255.0))
}

/// Parses one colour: a name (case and blanks ignored, as in R), `"transparent"`/`"NA"`,
/// or `#RGB`, `#RGBA`, `#RRGGBB`, `#RRGGBBAA`.
///
/// # Errors
/// `Error::Value` naming `arg` for an unknown name or a malformed hex colour.
pub fn parse_color(s: &str, arg: &'static str) -> Result<Rgba> {
    let t = s.trim();
    if t.starts_with('#') {
        return parse_hex(t).ok_or_else(|| {
            Error::value(
                arg,
                format!("invalid hex colour {s:?} (use #RRGGBB or #RRGGBBAA)"),
            )
        });
    }
    let key: String = t
        .chars()
        .filter(|c| !c.is_whitespace())
        .flat_map(char::to_lowercase)
        .collect();
    if key == "transparent" || key == "na" {
        return Ok([1.0, 1.0, 1.0, 0.0]);
    }
    let alias = match key.as_str() {
        "grey" => "gray",
        k => k,
    };
    if let Some(c) = table().get(alias) {
        return Ok([
            f64::from(c[0]) / 255.0,
            f64::from(c[1]) / 255.0,
            f64::from(c[2]) / 255.0,
            1.0,
        ]);
    }
    // R spells the numbered greys both ways (gray42/grey42); the table has both, so
    // only genuinely unknown names reach here.
    Err(Error::value(arg, format!("unknown colour {s:?}")))
}

/// R's `ScaleColor`: a channel in [0, 1] to 0..=255, rounding half up.
fn scale(x: f64) -> u8 {
    (255.0 * x + 0.5).clamp(0.0, 255.0) as u8
}

/// Formats an RGBA colour as R does: `#RRGGBB`, or `#RRGGBBAA` when `alpha` is given.
fn hex(rgb: [f64; 3], alpha: Option<f64>) -> String {
    let [r, g, b] = rgb.map(scale);
    match alpha {
        Some(a) => format!("#{r:02X}{g:02X}{b:02X}{:02X}", scale(a)),
        None => format!("#{r:02X}{g:02X}{b:02X}"),
    }
}

/// R's `hsv2rgb` (grDevices/src/colors.c).
fn hsv_to_rgb(h: f64, s: f64, v: f64) -> [f64; 3] {
    if !h.is_finite() || !s.is_finite() || !v.is_finite() {
        return [0.0; 3];
    }
    let mut t = 6.0 * (h % 1.0);
    let i = t.floor();
    t -= i;
    let p = v * (1.0 - s);
    let q = v * (1.0 - s * t);
    let u = v * (1.0 - (s * (1.0 - t)));
    match i as i64 {
        0 | 6 => [v, u, p],
        1 => [q, v, p],
        2 => [p, v, u],
        3 => [p, q, v],
        4 => [u, p, v],
        5 => [v, p, q],
        _ => [0.0; 3],
    }
}

/// R's `seq(from, to, length.out = n)`: `c(from, from + (1:(n-2)) * by, to)`, ending
/// exactly at `to`.
fn seq(from: f64, to: f64, n: usize) -> Vec<f64> {
    match n {
        0 => vec![],
        1 => vec![from],
        _ => {
            let by = (to - from) / (n - 1) as f64;
            let mut v: Vec<f64> = (0..n).map(|i| from + i as f64 * by).collect();
            v[n - 1] = to;
            v
        }
    }
}

fn hsv_hex(h: f64, s: f64, v: f64, alpha: Option<f64>) -> String {
    hex(hsv_to_rgb(h, s, v), alpha)
}

/// R's `rainbow(n, s = 1, v = 1, start = 0, end = max(1, n - 1) / n)`.
pub fn rainbow(n: usize, alpha: Option<f64>) -> Vec<String> {
    rainbow_range(n, 0.0, (n.max(2) - 1) as f64 / n.max(1) as f64, alpha)
}

fn rainbow_range(n: usize, start: f64, end: f64, alpha: Option<f64>) -> Vec<String> {
    if n == 0 {
        return vec![];
    }
    let end = if start > end { end + 1.0 } else { end };
    seq(start, end, n)
        .into_iter()
        .map(|h| hsv_hex(h % 1.0, 1.0, 1.0, alpha))
        .collect()
}

/// R's `heat.colors(n)`.
pub fn heat_colors(n: usize, alpha: Option<f64>) -> Vec<String> {
    let j = n / 4;
    let i = n - j;
    let mut out = rainbow_range(i, 0.0, 1.0 / 6.0, alpha);
    if j > 0 {
        let jf = j as f64;
        out.extend(
            seq(1.0 - 1.0 / (2.0 * jf), 1.0 / (2.0 * jf), j)
                .into_iter()
                .map(|s| hsv_hex(1.0 / 6.0, s, 1.0, alpha)),
        );
    }
    out
}

/// R's `terrain.colors(n)`.
pub fn terrain_colors(n: usize, alpha: Option<f64>) -> Vec<String> {
    if n == 0 {
        return vec![];
    }
    let k = n / 2;
    let h = [4.0 / 12.0, 2.0 / 12.0, 0.0];
    let s = [1.0, 1.0, 0.0];
    let v = [0.65, 0.9, 0.95];
    let mut out: Vec<String> = seq(h[0], h[1], k)
        .into_iter()
        .zip(seq(s[0], s[1], k))
        .zip(seq(v[0], v[1], k))
        .map(|((h, s), v)| hsv_hex(h, s, v, alpha))
        .collect();
    let m = n - k + 1;
    out.extend(
        seq(h[1], h[2], m)
            .into_iter()
            .zip(seq(s[1], s[2], m))
            .zip(seq(v[1], v[2], m))
            .skip(1)
            .map(|((h, s), v)| hsv_hex(h, s, v, alpha)),
    );
    out
}

/// R's `topo.colors(n)`.
pub fn topo_colors(n: usize, alpha: Option<f64>) -> Vec<String> {
    let j = n / 3;
    let k = n / 3;
    let i = n - j - k;
    let mut out: Vec<String> = seq(43.0 / 60.0, 31.0 / 60.0, i)
        .into_iter()
        .map(|h| hsv_hex(h, 1.0, 1.0, alpha))
        .collect();
    out.extend(
        seq(23.0 / 60.0, 11.0 / 60.0, j)
            .into_iter()
            .map(|h| hsv_hex(h, 1.0, 1.0, alpha)),
    );
    out.extend(
        seq(10.0 / 60.0, 6.0 / 60.0, k)
            .into_iter()
            .zip(seq(1.0, 0.3, k))
            .map(|(h, s)| hsv_hex(h, s, 1.0, alpha)),
    );
    out
}

/// R's `cm.colors(n)`.
pub fn cm_colors(n: usize, alpha: Option<f64>) -> Vec<String> {
    if n == 0 {
        return vec![];
    }
    let even = n.is_multiple_of(2);
    let k = n / 2;
    let l1 = k + 1 - usize::from(even);
    let l2 = n - k + usize::from(even);
    let mut out = Vec::with_capacity(n);
    if l1 > 0 {
        let to = if even { 0.5 / k as f64 } else { 0.0 };
        out.extend(
            seq(0.5, to, l1)
                .into_iter()
                .map(|s| hsv_hex(6.0 / 12.0, s, 1.0, alpha)),
        );
    }
    if l2 > 1 {
        out.extend(
            seq(0.0, 0.5, l2)
                .into_iter()
                .skip(1)
                .map(|s| hsv_hex(10.0 / 12.0, s, 1.0, alpha)),
        );
    }
    out
}

/// R's `gray.colors(n, start = 0.3, end = 0.9, gamma = 2.2)`.
pub fn gray_colors(n: usize, start: f64, end: f64, gamma: f64, alpha: Option<f64>) -> Vec<String> {
    seq(start.powf(gamma), end.powf(gamma), n)
        .into_iter()
        .map(|x| {
            let g = x.powf(1.0 / gamma);
            hex([g, g, g], alpha)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_and_hex() {
        assert_eq!(parse_color("green", "color").unwrap(), [0.0, 1.0, 0.0, 1.0]);
        assert_eq!(
            parse_color("Light Gray", "color").unwrap(),
            parse_color("lightgray", "c").unwrap()
        );
        assert_eq!(parse_color("#FF000080", "color").unwrap()[3], 128.0 / 255.0);
        assert_eq!(
            parse_color("teal", "c").unwrap(),
            [0.0, 128.0 / 255.0, 128.0 / 255.0, 1.0]
        );
        let e = parse_color("notacolour", "color2").unwrap_err();
        assert_eq!(e.to_string(), "color2: unknown colour \"notacolour\"");
        assert!(color_names().len() >= 657);
    }

    #[test]
    fn palettes_small_n() {
        assert_eq!(
            heat_colors(5, None),
            ["#FF0000", "#FF5500", "#FFAA00", "#FFFF00", "#FFFF80"]
        );
        assert_eq!(terrain_colors(2, None), ["#00A600", "#F2F2F2"]);
        assert_eq!(rainbow(2, None), ["#FF0000", "#00FFFF"]);
        assert_eq!(gray_colors(2, 0.3, 0.9, 2.2, None), ["#4D4D4D", "#E6E6E6"]);
        assert_eq!(cm_colors(2, None), ["#80FFFF", "#FF80FF"]);
        assert_eq!(topo_colors(1, None), ["#4C00FF"]);
        assert_eq!(heat_colors(1, Some(0.5)), ["#FF000080"]);
    }
}
