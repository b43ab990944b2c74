//! Insets: a second view pasted into a corner of a frame (e.g. a magnified
//! view of a detail that is below a pixel in the full frame), downscaled
//! with an area filter, framed by a border and captioned.

use image::imageops::{self, FilterType};
use image::{Rgba, RgbaImage};

use crate::scene::{Anchor, Color};
use crate::text::draw_text;

/// Where an inset goes and how it is framed.
#[derive(Debug, Clone)]
pub struct Inset {
    /// The inset's width as a fraction of the frame's width (0.1..=0.6);
    /// its height keeps the view's aspect.
    pub fraction: f64,
    /// Corner of the frame (`BottomRight`, `BottomLeft`, `TopRight` or `TopLeft`).
    pub corner: Anchor,
    /// Caption drawn inside the inset's top-left corner.
    pub caption: String,
    /// Caption size \[px\].
    pub caption_px: f32,
    /// Gap to the frame's edges and border width \[px\].
    pub margin_px: u32,
}

impl Inset {
    /// Border width \[px\]: a quarter of the margin, at least 2.
    pub fn border_px(&self) -> u32 {
        (self.margin_px / 4).max(2)
    }

    /// Where [`Inset::paste`] puts a `view_w` × `view_h` view in a
    /// `frame_w` × `frame_h` frame: (x, y, width, height) \[px\] inside the border.
    pub fn rect(&self, frame_w: u32, frame_h: u32, view_w: u32, view_h: u32) -> (u32, u32, u32, u32) {
        let fraction = self.fraction.clamp(0.1, 0.6);
        let w = ((frame_w as f64 * fraction).round() as u32).max(8);
        let h = ((w as f64 * view_h as f64 / view_w.max(1) as f64).round() as u32).clamp(8, frame_h);
        let (m, b) = (self.margin_px, self.border_px());
        let x = match self.corner {
            Anchor::BottomLeft | Anchor::TopLeft => m + b,
            _ => frame_w.saturating_sub(w + m + b),
        };
        let y = match self.corner {
            Anchor::TopLeft | Anchor::TopRight => m + b,
            _ => frame_h.saturating_sub(h + m + b),
        };
        (x, y, w, h)
    }

    /// Pastes `view` (an image of any size, e.g. rendered at the frame's own
    /// size with a zoomed camera) into `frame`: downscaled to
    /// `fraction` of the frame's width (area filter), with a dark-grey border
    /// and the caption. Returns the inset's rectangle (x, y, width, height) \[px\].
    pub fn paste(&self, frame: &mut RgbaImage, view: &RgbaImage) -> (u32, u32, u32, u32) {
        let (x, y, w, h) = self.rect(frame.width(), frame.height(), view.width(), view.height());
        let small = imageops::resize(view, w, h, FilterType::Triangle);
        let b = self.border_px();
        let border = Rgba([90, 90, 96, 255]);
        for yy in y.saturating_sub(b)..(y + h + b).min(frame.height()) {
            for xx in x.saturating_sub(b)..(x + w + b).min(frame.width()) {
                frame.put_pixel(xx, yy, border);
            }
        }
        imageops::replace(frame, &small, x as i64, y as i64);
        if !self.caption.is_empty() {
            let pad = 0.4 * self.caption_px as f64;
            draw_text(frame, &self.caption, x as f64 + pad, y as f64 + pad, Anchor::TopLeft, self.caption_px, Color::BLACK, Some(Color::WHITE.with_alpha(0.85)));
        }
        (x, y, w, h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_inset_lands_in_its_corner_downscaled_and_framed() {
        let mut frame = RgbaImage::from_pixel(300, 200, Rgba([255, 255, 255, 255]));
        // A view: left half red, right half blue.
        let view = RgbaImage::from_fn(300, 200, |x, _| if x < 150 { Rgba([255, 0, 0, 255]) } else { Rgba([0, 0, 255, 255]) });
        let inset = Inset { fraction: 1.0 / 3.0, corner: Anchor::BottomRight, caption: String::new(), caption_px: 10.0, margin_px: 8 };
        let (x, y, w, h) = inset.paste(&mut frame, &view);
        assert_eq!((w, h), (100, 67));
        assert_eq!((x + w + 8 + 2, y + h + 8 + 2), (300, 200));
        // Red on the left of the inset, blue on the right, border around, white outside.
        assert_eq!(frame.get_pixel(x + 10, y + 30).0, [255, 0, 0, 255]);
        assert_eq!(frame.get_pixel(x + w - 10, y + 30).0, [0, 0, 255, 255]);
        assert_eq!(frame.get_pixel(x - 1, y + 30).0, [90, 90, 96, 255]);
        assert_eq!(frame.get_pixel(x - 5, y + 30).0, [255, 255, 255, 255]);
        assert_eq!(frame.get_pixel(10, 10).0, [255, 255, 255, 255]);
        // A caption puts dark ink inside the inset's top-left.
        let mut f2 = RgbaImage::from_pixel(300, 200, Rgba([255, 255, 255, 255]));
        let white = RgbaImage::from_pixel(300, 200, Rgba([255, 255, 255, 255]));
        let captioned = Inset { caption: "×20".into(), corner: Anchor::TopLeft, ..inset };
        let (x, y, _, _) = captioned.paste(&mut f2, &white);
        let ink = (x..x + 40).flat_map(|xx| (y..y + 20).map(move |yy| (xx, yy))).filter(|&(xx, yy)| f2.get_pixel(xx, yy).0[0] < 128).count();
        assert!(ink > 5, "caption ink {ink} px");
    }
}
