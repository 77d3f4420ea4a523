//! PNG coding of straight RGBA8 pictures.

use crate::error::{Error, Result};

/// Encodes a straight RGBA8 buffer as PNG.
///
/// # Errors
/// `Error::Shape` naming `rgba` for a buffer of another size; `Error::Io` when encoding fails.
pub fn encode_png(rgba: &[u8], width: u32, height: u32) -> Result<Vec<u8>> {
    use image::ImageEncoder;
    if rgba.len() != width as usize * height as usize * 4 {
        return Err(Error::shape(
            "rgba",
            format!("expected {width} x {height} x 4 bytes, got {}", rgba.len()),
        ));
    }
    let mut buf = Vec::new();
    image::codecs::png::PngEncoder::new_with_quality(
        &mut buf,
        image::codecs::png::CompressionType::Fast,
        image::codecs::png::FilterType::Adaptive,
    )
    .write_image(rgba, width, height, image::ExtendedColorType::Rgba8)
    .map_err(|e| Error::Io(format!("PNG encoding failed: {e}")))?;
    Ok(buf)
}

/// Decodes a PNG into `(width, height, straight RGBA8)`.
///
/// # Errors
/// `Error::Value` naming `png` for bytes that are not a readable PNG.
pub fn decode_png(bytes: &[u8]) -> Result<(u32, u32, Vec<u8>)> {
    let img = image::load_from_memory_with_format(bytes, image::ImageFormat::Png)
        .map_err(|e| Error::value("png", format!("not a readable PNG: {e}")))?
        .to_rgba8();
    let (w, h) = img.dimensions();
    Ok((w, h, img.into_raw()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_roundtrip() {
        let px: Vec<u8> = (0..4 * 3 * 2).map(|i| i as u8 * 10).collect();
        let png = encode_png(&px, 3, 2).unwrap();
        let (w, h, back) = decode_png(&png).unwrap();
        assert_eq!((w, h), (3, 2));
        assert_eq!(back, px);
    }
}
