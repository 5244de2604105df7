//! Images in linear light (DESIGN §1): the `f32` RGB buffer every method writes, and the
//! writers that encode it (PNG through a transfer curve, EXR linear), heat maps and contact
//! sheets. Named `imaging`, not `image`, so it does not shadow the `image` crate.

pub mod encode;
pub mod font;
pub mod heatmap;
pub mod sheet;

pub use encode::{ImageError, TransferCurve, read_image, write_image, write_image_with};
pub use heatmap::heatmap;
pub use sheet::{
    ColumnLayout, Crop, SheetError, SheetLayout, SheetOptions, contact_sheet,
    contact_sheet_with_layout,
};

use glam::Vec3;

use crate::buffer;
use crate::scene::Rgb;

/// A `width × height` image of linear RGB, row-major, y down.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Rgb>,
}

impl LinearImage {
    /// An image filled with `color` (in parallel, [`buffer::filled`]).
    pub fn filled(width: u32, height: u32, color: Rgb) -> Self {
        Self {
            width,
            height,
            pixels: buffer::filled(color, width as usize * height as usize),
        }
    }

    /// A black image.
    pub fn black(width: u32, height: u32) -> Self {
        Self::filled(width, height, Vec3::ZERO)
    }

    /// Index of pixel `(x, y)`.
    #[inline]
    pub fn index(&self, x: u32, y: u32) -> usize {
        y as usize * self.width as usize + x as usize
    }

    /// Pixel `(x, y)`.
    #[inline]
    pub fn get(&self, x: u32, y: u32) -> Rgb {
        self.pixels[self.index(x, y)]
    }

    /// Sets pixel `(x, y)`.
    #[inline]
    pub fn set(&mut self, x: u32, y: u32, c: Rgb) {
        let i = self.index(x, y);
        self.pixels[i] = c;
    }

    /// Bytes held by the pixels.
    pub fn bytes(&self) -> usize {
        self.pixels.len() * std::mem::size_of::<Rgb>()
    }

    /// True when the buffer holds exactly `width × height` pixels (the fields are public, so
    /// functions that index check this instead of panicking).
    pub fn is_well_formed(&self) -> bool {
        self.pixels.len() as u64 == self.width as u64 * self.height as u64
    }

    /// The `width × height` sub-image with top-left corner `(x, y)`, or `None` when it does
    /// not lie inside the image.
    pub fn crop(&self, x: u32, y: u32, width: u32, height: u32) -> Option<LinearImage> {
        let fits = |o: u32, n: u32, total: u32| o.checked_add(n).is_some_and(|e| e <= total);
        if !self.is_well_formed() || !fits(x, width, self.width) || !fits(y, height, self.height) {
            return None;
        }
        let mut pixels = Vec::with_capacity(width as usize * height as usize);
        for yy in y..y + height {
            let row = self.index(x, yy);
            pixels.extend_from_slice(&self.pixels[row..row + width as usize]);
        }
        Some(LinearImage {
            width,
            height,
            pixels,
        })
    }

    /// Nearest-neighbour enlargement: every pixel becomes a `factor × factor` block. `None`
    /// when the image is malformed or the enlarged size overflows `u32`.
    pub fn zoom_nearest(&self, factor: u32) -> Option<LinearImage> {
        if !self.is_well_formed() {
            return None;
        }
        let (w, h) = (
            self.width.checked_mul(factor)?,
            self.height.checked_mul(factor)?,
        );
        let mut pixels = Vec::with_capacity(w as usize * h as usize);
        for y in 0..h {
            for x in 0..w {
                pixels.push(self.pixels[self.index(x / factor, y / factor)]);
            }
        }
        Some(LinearImage {
            width: w,
            height: h,
            pixels,
        })
    }

    /// Copies `src` with its top-left corner at `(x, y)`, clipped to this image. Does nothing
    /// when either buffer is malformed.
    pub fn blit(&mut self, src: &LinearImage, x: u32, y: u32) {
        if !self.is_well_formed() || !src.is_well_formed() {
            return;
        }
        let w = src.width.min(self.width.saturating_sub(x));
        let h = src.height.min(self.height.saturating_sub(y));
        for yy in 0..h {
            let from = src.index(0, yy);
            let to = self.index(x, y + yy);
            self.pixels[to..to + w as usize].copy_from_slice(&src.pixels[from..from + w as usize]);
        }
    }
}

/// Two images that should have the same size do not (or one's buffer does not hold
/// `width × height` pixels).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error(
    "image is {}×{} ({} pixels) but the reference is {}×{} ({} pixels)",
    image.0, image.1, image.2, reference.0, reference.1, reference.2
)]
pub struct SizeMismatch {
    /// `(width, height, pixels in the buffer)` of the image.
    pub image: (u32, u32, usize),
    /// `(width, height, pixels in the buffer)` of the reference.
    pub reference: (u32, u32, usize),
}

impl SizeMismatch {
    /// `Ok` when both images are well formed and of the same size.
    pub fn check(image: &LinearImage, reference: &LinearImage) -> Result<(), SizeMismatch> {
        let same = image.width == reference.width && image.height == reference.height;
        if same && image.is_well_formed() && reference.is_well_formed() {
            Ok(())
        } else {
            Err(SizeMismatch {
                image: (image.width, image.height, image.pixels.len()),
                reference: (reference.width, reference.height, reference.pixels.len()),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numbered(w: u32, h: u32) -> LinearImage {
        LinearImage {
            width: w,
            height: h,
            pixels: (0..w * h).map(|i| Vec3::splat(i as f32)).collect(),
        }
    }

    #[test]
    fn crop_zoom_and_blit() {
        let img = numbered(4, 3);
        let c = img.crop(1, 1, 2, 2).unwrap();
        assert_eq!(c.pixels, [5.0, 6.0, 9.0, 10.0].map(Vec3::splat).to_vec());
        assert!(img.crop(3, 0, 2, 1).is_none());
        assert!(img.crop(0, 0, 4, 4).is_none());
        assert!(img.crop(u32::MAX, 0, 2, 1).is_none());
        assert_eq!(img.crop(0, 0, 4, 3).unwrap(), img);

        let z = c.zoom_nearest(3).unwrap();
        assert_eq!((z.width, z.height), (6, 6));
        assert_eq!(z.get(2, 2), Vec3::splat(5.0));
        assert_eq!(z.get(3, 2), Vec3::splat(6.0));
        assert_eq!(z.get(5, 5), Vec3::splat(10.0));
        assert!(img.zoom_nearest(u32::MAX).is_none());

        let mut dst = LinearImage::black(3, 3);
        dst.blit(&img, 1, 2); // clipped to 2 × 1
        assert_eq!(dst.get(1, 2), Vec3::splat(0.0));
        assert_eq!(dst.get(2, 2), Vec3::splat(1.0));
        assert_eq!(dst.get(0, 2), Vec3::ZERO);
        dst.blit(&img, 7, 7); // entirely outside: nothing, no panic
        let mut broken = numbered(2, 2);
        broken.pixels.pop();
        assert!(!broken.is_well_formed());
        assert!(broken.crop(0, 0, 1, 1).is_none());
        assert!(SizeMismatch::check(&broken, &numbered(2, 2)).is_err());
        assert!(SizeMismatch::check(&img, &numbered(4, 3)).is_ok());
    }
}
