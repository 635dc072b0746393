//! Text in raster pictures: an 8x8 bitmap font (font8x8's basic and Latin-1
//! glyphs, so `µ` and `°` draw), scaled by whole pixels. A bitmap needs no
//! font installed on the machine that draws, as a headless node may lack one.

use font8x8::UnicodeFonts;
use tiny_skia::{Paint, Pixmap, Rect, Transform};

/// The advance of one character at `scale`, in pixels.
pub(crate) fn advance(scale: u32) -> u32 {
    8 * scale
}

/// Draws `text` in `rgb` from (`left`, `top`), each glyph pixel `scale`
/// pixels wide, clipped to `max_width` pixels; characters the font lacks
/// are drawn as `?`.
pub(crate) fn draw_text(
    pixmap: &mut Pixmap,
    text: &str,
    (left, top): (u32, u32),
    scale: u32,
    rgb: [u8; 3],
    max_width: u32,
) {
    let mut paint = Paint::default();
    paint.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
    for (i, c) in text.chars().enumerate() {
        let x0 = left + i as u32 * advance(scale);
        if x0 + advance(scale) > left + max_width {
            break;
        }
        let glyph = font8x8::BASIC_FONTS
            .get(c)
            .or_else(|| font8x8::LATIN_FONTS.get(c))
            .or_else(|| font8x8::BASIC_FONTS.get('?'))
            .unwrap_or([0; 8]);
        for (y, bits) in glyph.iter().enumerate() {
            for x in 0..8 {
                if bits & (1 << x) != 0 {
                    let (px, py) = (x0 + x * scale, top + y as u32 * scale);
                    if let Some(r) = Rect::from_xywh(px as f32, py as f32, scale as f32, scale as f32) {
                        pixmap.fill_rect(r, &paint, Transform::identity(), None);
                    }
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dark_pixels(text: &str) -> usize {
        let mut p = Pixmap::new(100, 20).unwrap();
        draw_text(&mut p, text, (0, 0), 1, [0, 0, 0], 100);
        p.pixels().iter().filter(|c| c.alpha() > 0).count()
    }

    #[test]
    fn micro_and_basic_glyphs_draw_and_unknown_ones_are_marked() {
        assert!(dark_pixels("µ") > 0, "µ is in the Latin-1 glyphs");
        assert!(dark_pixels("10 um") > dark_pixels("10"));
        assert_eq!(dark_pixels("\u{4e2d}"), dark_pixels("?"));
    }
}
