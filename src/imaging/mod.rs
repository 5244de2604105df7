//! Images in linear light (DESIGN §1): the `f32` RGB buffer every method writes, and the
//! writers that encode it (PNG through a transfer curve, EXR linear), heat maps and contact
//! sheets. Named `imaging`, not `image`, so it does not shadow the `image` crate.

use glam::Vec3;

use crate::scene::Rgb;

/// A `width × height` image of linear RGB, row-major, y down.
#[derive(Clone, Debug, PartialEq)]
pub struct LinearImage {
    pub width: u32,
    pub height: u32,
    pub pixels: Vec<Rgb>,
}

impl LinearImage {
    /// An image filled with `color`.
    pub fn filled(width: u32, height: u32, color: Rgb) -> Self {
        Self {
            width,
            height,
            pixels: vec![color; width as usize * height as usize],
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
}
