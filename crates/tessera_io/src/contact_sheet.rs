//! Contact sheets: many runs' pictures tiled into one PNG, in a grid, each
//! tile labelled with the parameters of its run (an 8x8 bitmap font, so that
//! no font needs to be installed where the sheet is made).

use crate::text::{advance, draw_text};
use tiny_skia::{Color, Paint, Pixmap, PixmapPaint, Rect, Transform};

/// One tile of a contact sheet.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SheetTile {
    /// The picture (PNG bytes); `None` draws a grey placeholder (a run that
    /// left no picture).
    pub png: Option<Vec<u8>>,
    /// Lines of text above the picture.
    pub label: Vec<String>,
}

/// Pixels per font pixel.
const TEXT_SCALE: u32 = 2;
/// Height of one text line, pixels.
const LINE: u32 = 8 * TEXT_SCALE + 4;
/// Gap between tiles, pixels.
const GAP: u32 = 8;

/// Tiles `tiles` row by row, `columns` per row, each picture scaled to
/// `tile_width` pixels wide, and returns the sheet as PNG bytes.
///
/// ```
/// use tessera_io::{Disc, PictureInput, SheetTile, contact_sheet, render_png};
/// let disc = PictureInput {
///     dimension: 2,
///     discs: vec![Disc { centre: [0.0; 3], radius: 1e-6, colour: [200, 50, 50] }],
///     ..PictureInput::default()
/// };
/// let tile = SheetTile { png: Some(render_png(&disc, 100).unwrap()), label: vec!["k=1".into()] };
/// let missing = SheetTile { png: None, label: vec!["k=2".into(), "missing".into()] };
/// let sheet = contact_sheet(&[tile, missing], 2, 120).unwrap();
/// assert_eq!(&sheet[1..4], b"PNG");
/// ```
pub fn contact_sheet(tiles: &[SheetTile], columns: usize, tile_width: u32) -> Result<Vec<u8>, String> {
    if tiles.is_empty() || columns == 0 || tile_width < 16 {
        return Err("a contact sheet needs at least one tile, one column and tiles 16 px wide".into());
    }
    let pictures: Vec<Option<Pixmap>> = tiles
        .iter()
        .map(|t| t.png.as_ref().map(|bytes| Pixmap::decode_png(bytes).map_err(|e| e.to_string())).transpose())
        .collect::<Result<_, _>>()?;
    let scaled_height = |p: &Pixmap| (f64::from(p.height()) * f64::from(tile_width) / f64::from(p.width())).ceil();
    let picture_h = pictures.iter().flatten().map(scaled_height).fold(f64::from(tile_width) * 0.5, f64::max) as u32;
    // a line longer than the tile continues on the next: a parameter's value
    // (a JSON array, a kind table) is read whole
    let per_line = (tile_width / advance(TEXT_SCALE)).max(1) as usize;
    let labels: Vec<Vec<String>> = tiles.iter().map(|t| wrapped(&t.label, per_line)).collect();
    let label_lines = labels.iter().map(Vec::len).max().unwrap_or(0) as u32;
    let tile_h = label_lines * LINE + picture_h;
    let rows = tiles.len().div_ceil(columns) as u32;
    let columns_used = columns.min(tiles.len()) as u32;
    let width = columns_used * tile_width + (columns_used + 1) * GAP;
    let height = rows * tile_h + (rows + 1) * GAP;
    let mut sheet = Pixmap::new(width, height).ok_or("contact sheet size out of range")?;
    sheet.fill(Color::WHITE);
    for (k, (label, picture)) in labels.iter().zip(&pictures).enumerate() {
        let (col, row) = ((k % columns) as u32, (k / columns) as u32);
        let left = GAP + col * (tile_width + GAP);
        let top = GAP + row * (tile_h + GAP);
        for (line, text) in label.iter().enumerate() {
            draw_text(&mut sheet, text, (left, top + line as u32 * LINE + 2), TEXT_SCALE, [0, 0, 0], tile_width);
        }
        let picture_top = top + label_lines * LINE;
        match picture {
            Some(p) => {
                let s = f64::from(tile_width) / f64::from(p.width());
                let transform = Transform::from_row(s as f32, 0.0, 0.0, s as f32, left as f32, picture_top as f32);
                let paint = PixmapPaint { quality: tiny_skia::FilterQuality::Bilinear, ..PixmapPaint::default() };
                sheet.draw_pixmap(0, 0, p.as_ref(), &paint, transform, None);
            }
            None => {
                if let Some(r) = Rect::from_xywh(left as f32, picture_top as f32, tile_width as f32, picture_h as f32) {
                    sheet.fill_rect(r, &solid([225, 225, 225]), Transform::identity(), None);
                }
            }
        }
    }
    sheet.encode_png().map_err(|e| e.to_string())
}

/// `label`'s lines cut into pieces of at most `per_line` characters.
fn wrapped(label: &[String], per_line: usize) -> Vec<String> {
    label
        .iter()
        .flat_map(|line| {
            let chars: Vec<char> = line.chars().collect();
            if chars.is_empty() {
                vec![String::new()]
            } else {
                chars.chunks(per_line).map(|c| c.iter().collect()).collect()
            }
        })
        .collect()
}

fn solid(rgb: [u8; 3]) -> Paint<'static> {
    let mut paint = Paint::default();
    paint.set_color_rgba8(rgb[0], rgb[1], rgb[2], 255);
    paint
}

#[cfg(test)]
mod tests {
    use super::*;

    fn square(rgb: [u8; 3], w: u32, h: u32) -> Vec<u8> {
        let mut p = Pixmap::new(w, h).unwrap();
        p.fill(Color::from_rgba8(rgb[0], rgb[1], rgb[2], 255));
        p.encode_png().unwrap()
    }

    #[test]
    fn tiles_sit_in_their_grid_cells() {
        let red = SheetTile { png: Some(square([255, 0, 0], 50, 50)), label: vec!["a".into()] };
        let blue = SheetTile { png: Some(square([0, 0, 255], 100, 100)), label: vec!["b".into()] };
        let grey = SheetTile { png: None, label: vec![] };
        let sheet = Pixmap::decode_png(&contact_sheet(&[red, blue, grey], 2, 40).unwrap()).unwrap();
        // two columns of 40 px, two rows of one label line plus a 40 px picture
        assert_eq!(sheet.width(), 2 * 40 + 3 * GAP);
        assert_eq!(sheet.height(), 2 * (LINE + 40) + 3 * GAP);
        let at = |x: u32, y: u32| {
            let c = sheet.pixel(x, y).unwrap();
            (c.red(), c.green(), c.blue())
        };
        let picture_mid = GAP + LINE + 20;
        assert_eq!(at(GAP + 20, picture_mid), (255, 0, 0));
        assert_eq!(at(2 * GAP + 40 + 20, picture_mid), (0, 0, 255));
        assert_eq!(at(GAP + 20, 2 * GAP + LINE + 40 + LINE + 20), (225, 225, 225));
    }

    #[test]
    fn long_labels_continue_on_the_next_lines_within_the_tile() {
        let tile = SheetTile { png: None, label: vec!["WWWWW".into(), "k".into()] };
        let sheet = Pixmap::decode_png(&contact_sheet(&[tile], 1, 32).unwrap()).unwrap();
        // two 16 px characters per 32 px line: "WW", "WW", "W", then "k";
        // the grey placeholder (16 px, half the width) follows the four lines
        assert_eq!(sheet.height(), 2 * GAP + 4 * LINE + 16);
        let dark: Vec<(u32, u32)> = (0..sheet.width())
            .flat_map(|x| (0..sheet.height()).map(move |y| (x, y)))
            .filter(|&(x, y)| sheet.pixel(x, y).unwrap().red() == 0)
            .collect();
        assert!(dark.iter().all(|&(x, _)| x < GAP + 32), "nothing is drawn beyond the tile");
        let line_of = |y: u32| (y - GAP) / LINE;
        let lines: std::collections::BTreeSet<u32> = dark.iter().map(|&(_, y)| line_of(y)).collect();
        assert_eq!(lines, (0..4).collect(), "text on each of the four lines");
    }
}
