//! Text for contact sheets and GIF labels (Crow's Fig. 14 shows its images side by side; ours
//! name each one): DejaVu Sans, bundled with the crate (Bitstream Vera licence,
//! `src/imaging/fonts/DejaVuSans-LICENSE.txt`) so that no system font is needed, its outlines
//! rasterized by `ab_glyph` into exact coverage and laid over the image in linear light.
//! The charts use the same font (registered with plotters).

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};

use super::LinearImage;
use crate::scene::Rgb;

/// The bundled font file (DejaVu Sans).
pub static DEJAVU_SANS: &[u8] = include_bytes!("fonts/DejaVuSans.ttf");

/// Pixel size of text at scale 1: the em is 12 px, capitals are about 9 px tall.
pub const BASE_SIZE: f32 = 12.0;

fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(DEJAVU_SANS).ok())
        .as_ref()
}

/// The glyphs of one line of `text` at `scale`, positioned with the pen starting at
/// `(x, y)` (top of the line), kerned.
fn layout(text: &str, scale: u32, x: f32, y: f32) -> Vec<ab_glyph::Glyph> {
    let Some(font) = font() else {
        return Vec::new();
    };
    let px = PxScale::from(BASE_SIZE * scale as f32);
    let scaled = font.as_scaled(px);
    let mut caret = x;
    let mut last = None;
    let mut out = Vec::new();
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(prev) = last {
            caret += scaled.kern(prev, id);
        }
        out.push(id.with_scale_and_position(px, point(caret, y + scaled.ascent())));
        caret += scaled.h_advance(id);
        last = Some(id);
    }
    out
}

/// Width in image pixels of one line of `text` at `scale` (its advance, rounded up).
pub fn text_width(text: &str, scale: u32) -> u32 {
    let Some(font) = font() else {
        return 0;
    };
    let scaled = font.as_scaled(PxScale::from(BASE_SIZE * scale as f32));
    let end = layout(text, scale, 0.0, 0.0)
        .last()
        .map_or(0.0, |g| g.position.x + scaled.h_advance(g.id));
    end.ceil().max(0.0) as u32
}

/// Height in image pixels of one line of text at `scale`: ascent to descent.
pub fn text_height(scale: u32) -> u32 {
    font().map_or(0, |font| {
        let scaled = font.as_scaled(PxScale::from(BASE_SIZE * scale as f32));
        (scaled.ascent() - scaled.descent()).ceil() as u32
    })
}

/// Draws one line of `text` with the top-left corner of its line box at `(x, y)`, each pixel
/// blended toward `color` by the glyphs' coverage; whatever falls outside the image is
/// clipped.
pub fn draw_text(image: &mut LinearImage, x: i64, y: i64, text: &str, scale: u32, color: Rgb) {
    let Some(font) = font() else {
        return;
    };
    if !image.is_well_formed() {
        return;
    }
    let (w, h) = (i64::from(image.width), i64::from(image.height));
    for glyph in layout(text, scale, x as f32, y as f32) {
        let Some(outlined) = font.outline_glyph(glyph) else {
            continue;
        };
        let bounds = outlined.px_bounds();
        let (x0, y0) = (bounds.min.x as i64, bounds.min.y as i64);
        outlined.draw(|gx, gy, coverage| {
            let (px, py) = (x0 + i64::from(gx), y0 + i64::from(gy));
            if (0..w).contains(&px) && (0..h).contains(&py) && coverage > 0.0 {
                let c = coverage.min(1.0);
                let (px, py) = (px as u32, py as u32);
                let under = image.get(px, py);
                image.set(px, py, under * (1.0 - c) + color * c);
            }
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn the_bundled_font_parses_and_measures_text() {
        assert!(font().is_some());
        assert!(
            text_height(1) >= 12 && text_height(1) <= 16,
            "{}",
            text_height(1)
        );
        assert_eq!(text_height(2), text_height(1) * 2);
        let w = text_width("records/k=8", 1);
        assert!((50..90).contains(&w), "{w}");
        assert!(text_width("gg", 1) > text_width("g", 1));
        assert_eq!(text_width("", 1), 0);
    }

    #[test]
    fn text_is_drawn_inside_its_measured_box_and_clipped() {
        let mut img = LinearImage::black(80, 24);
        let white = Vec3::ONE;
        draw_text(&mut img, 2, 3, "Hgp", 1, white);
        let (tw, th) = (text_width("Hgp", 1) as i64, text_height(1) as i64);
        let mut ink = 0.0;
        for y in 0..24i64 {
            for x in 0..80i64 {
                let v = img.get(x as u32, y as u32).x;
                assert!((0.0..=1.0).contains(&v));
                if v > 0.0 {
                    // A pixel or so of anti-aliasing beyond the advance box at most.
                    assert!(x >= 1 && x <= 2 + tw && y >= 2 && y <= 3 + th, "({x}, {y})");
                    ink += v;
                }
            }
        }
        assert!(ink > 20.0, "{ink}");
        // 'H' is fully inked across its crossbar somewhere.
        assert!(img.pixels.iter().any(|p| p.x > 0.95));
        let before = img.clone();
        draw_text(&mut img, -1000, -1000, "abc", 3, white);
        draw_text(&mut img, 1000, 5, "abc", 3, white);
        assert_eq!(img, before);
    }
}
