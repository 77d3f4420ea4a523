//! Text in pictures (titles and labels): `DejaVu` Sans, rasterised by `ab_glyph`.

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont};

use super::picture::Picture;

const FONT_BYTES: &[u8] = include_bytes!("../../data/DejaVuSans.ttf");

fn font() -> Option<&'static FontRef<'static>> {
    static F: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    F.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).ok())
        .as_ref()
}

/// The advance width of `text` at `px` pixels.
pub fn text_width(text: &str, px: f64) -> f64 {
    let Some(f) = font() else { return 0.0 };
    let sf = f.as_scaled(PxScale::from(px as f32));
    text.chars()
        .map(|c| f64::from(sf.h_advance(f.glyph_id(c))))
        .sum()
}

/// Draws `text` with its baseline at `y`, starting at `x`, `px` pixels high, anti-aliased.
pub fn draw_text(pic: &mut Picture, text: &str, x: f64, y: f64, px: f64, color: [f64; 4]) {
    let Some(f) = font() else { return };
    let scale = PxScale::from(px as f32);
    let sf = f.as_scaled(scale);
    let mut pen = x as f32;
    let mut prev = None;
    for ch in text.chars() {
        let id = f.glyph_id(ch);
        if let Some(p) = prev {
            pen += sf.kern(p, id);
        }
        let g = id.with_scale_and_position(scale, ab_glyph::point(pen, y as f32));
        pen += sf.h_advance(id);
        prev = Some(id);
        if let Some(og) = f.outline_glyph(g) {
            let b = og.px_bounds();
            og.draw(|gx, gy, cover| {
                pic.blend(
                    b.min.x as i64 + i64::from(gx),
                    b.min.y as i64 + i64::from(gy),
                    color,
                    f64::from(cover),
                );
            });
        }
    }
}
