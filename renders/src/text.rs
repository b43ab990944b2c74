//! Text: the bundled DejaVu Sans font, layout and CPU compositing of labels
//! into RGBA images (after read-back).

use crate::camera::Camera;
use crate::scene::{Anchor, Color, Label, LabelPos};
use ab_glyph::{Font, FontRef, PxScale, ScaleFont};
use image::RgbaImage;
use std::sync::OnceLock;

static FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Name under which the bundled font is known (also the SVG `font-family` of plots).
pub const FONT_FAMILY: &str = "DejaVu Sans";

/// The bundled font file (DejaVu Sans 2.37, TrueType; licence in
/// `renders/assets/DejaVu-LICENSE.txt`: Bitstream Vera licence, free to use
/// and redistribute).
pub fn font_bytes() -> &'static [u8] {
    FONT_BYTES
}

pub(crate) fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(FONT_BYTES).expect("bundled DejaVuSans.ttf parses"))
}

/// A text box in pixels: left, top, right, bottom (x right, y down, origin at
/// the image's top-left corner). May extend past the image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextBox {
    /// Left edge, px.
    pub x0: f64,
    /// Top edge, px.
    pub y0: f64,
    /// Right edge, px.
    pub x1: f64,
    /// Bottom edge, px.
    pub y1: f64,
}

impl TextBox {
    /// Width, px.
    pub fn width(&self) -> f64 {
        self.x1 - self.x0
    }
    /// Height, px.
    pub fn height(&self) -> f64 {
        self.y1 - self.y0
    }
}

/// Size (width, height) in px of `text` set at `size_px` (height of one line
/// = ascent + descent; lines separated by `\n` add the font's line gap).
pub fn text_size(text: &str, size_px: f32) -> (f64, f64) {
    let f = font().as_scaled(PxScale::from(size_px.max(0.0)));
    let line_h = (f.ascent() - f.descent()) as f64;
    let mut w = 0.0f64;
    let mut n = 0;
    for line in text.split('\n') {
        n += 1;
        w = w.max(line_width(&f, line) as f64);
    }
    let gap = f.line_gap() as f64;
    (w, n as f64 * line_h + (n - 1) as f64 * gap)
}

fn line_width<F: Font, S: ScaleFont<F>>(f: &S, line: &str) -> f32 {
    let mut x = 0.0;
    let mut prev = None;
    for c in line.chars() {
        let id = f.glyph_id(c);
        if let Some(p) = prev {
            x += f.kern(p, id);
        }
        x += f.h_advance(id);
        prev = Some(id);
    }
    x
}

/// Alpha-blends colour `c` with coverage `cov` (0..=1) over pixel (x, y),
/// in sRGB space; pixels outside the image are ignored.
fn blend(img: &mut RgbaImage, x: i64, y: i64, c: [f32; 4], cov: f32) {
    if x < 0 || y < 0 || x >= img.width() as i64 || y >= img.height() as i64 {
        return;
    }
    let a = (c[3] * cov).clamp(0.0, 1.0);
    if a <= 0.0 {
        return;
    }
    let p = img.get_pixel_mut(x as u32, y as u32);
    let da = p.0[3] as f32 / 255.0;
    let oa = a + da * (1.0 - a);
    for i in 0..3 {
        let d = p.0[i] as f32 / 255.0;
        let o = if oa > 0.0 { (c[i] * a + d * da * (1.0 - a)) / oa } else { 0.0 };
        p.0[i] = (o * 255.0 + 0.5).clamp(0.0, 255.0) as u8;
    }
    p.0[3] = (oa * 255.0 + 0.5).clamp(0.0, 255.0) as u8;
}

/// Draws `text` into `img` with the bundled font: the point `anchor` of the
/// text box is placed at pixel position (`x`, `y`) (x right, y down). Glyphs
/// are anti-aliased and alpha-blended (colour `color`, sRGB, alpha =
/// opacity); `background`, if given, fills the box padded by `size_px / 5`
/// first. Returns the text box (without padding). Parts outside the image
/// are clipped.
#[allow(clippy::too_many_arguments)]
pub fn draw_text(
    img: &mut RgbaImage,
    text: &str,
    x: f64,
    y: f64,
    anchor: Anchor,
    size_px: f32,
    color: Color,
    background: Option<Color>,
) -> TextBox {
    let (w, h) = text_size(text, size_px);
    let (fx, fy) = anchor.fractions();
    let x0 = (x - fx * w).round();
    let y0 = (y - fy * h).round();
    let tb = TextBox { x0, y0, x1: x0 + w, y1: y0 + h };
    if !(x0.is_finite() && y0.is_finite()) || size_px <= 0.0 {
        return tb;
    }
    if let Some(bg) = background {
        let pad = (size_px / 5.0) as f64;
        let c = [bg.r, bg.g, bg.b, bg.a];
        let (bx0, by0) = ((x0 - pad).floor() as i64, (y0 - pad).floor() as i64);
        let (bx1, by1) = ((tb.x1 + pad).ceil() as i64, (tb.y1 + pad).ceil() as i64);
        for py in by0.max(0)..by1.min(img.height() as i64) {
            for px in bx0.max(0)..bx1.min(img.width() as i64) {
                blend(img, px, py, c, 1.0);
            }
        }
    }
    let scale = PxScale::from(size_px);
    let f = font().as_scaled(scale);
    let c = [color.r, color.g, color.b, color.a];
    let line_step = (f.ascent() - f.descent() + f.line_gap()) as f64;
    for (li, line) in text.split('\n').enumerate() {
        let lw = line_width(&f, line) as f64;
        // Lines are aligned within the box like the anchor (left/centre/right).
        let lx = x0 + fx * (w - lw);
        let baseline = y0 + li as f64 * line_step + f.ascent() as f64;
        let mut pen = 0.0f32;
        let mut prev = None;
        for ch in line.chars() {
            let id = f.glyph_id(ch);
            if let Some(p) = prev {
                pen += f.kern(p, id);
            }
            let glyph = id.with_scale_and_position(scale, ab_glyph::point(lx as f32 + pen, baseline as f32));
            pen += f.h_advance(id);
            prev = Some(id);
            if let Some(og) = font().outline_glyph(glyph) {
                let b = og.px_bounds();
                let (gx, gy) = (b.min.x.floor() as i64, b.min.y.floor() as i64);
                og.draw(|dx, dy, cov| blend(img, gx + dx as i64, gy + dy as i64, c, cov));
            }
        }
    }
    tb
}

/// Pixel position of a label for an image `w`×`h` seen by `camera`, or
/// `None` when it is behind a perspective camera or not finite.
pub(crate) fn label_position(label: &Label, camera: &Camera, w: u32, h: u32) -> Option<(f64, f64)> {
    let (x, y) = match label.pos {
        LabelPos::Screen { x, y } => (x, y),
        LabelPos::Relative { fx, fy, offset_px } => (fx * w as f64 + offset_px.0, fy * h as f64 + offset_px.1),
        LabelPos::World { point, offset_px } => {
            if camera.is_perspective() && camera.to_view(&point).z <= 0.0 {
                return None;
            }
            let (px, py) = camera.project(&point, w, h);
            (px + offset_px.0, py + offset_px.1)
        }
    };
    (x.is_finite() && y.is_finite()).then_some((x, y))
}

/// A label with its resolved pixel position (computed at submit time, drawn
/// after read-back, possibly on another thread).
#[derive(Clone, Debug)]
pub(crate) struct PlacedLabel {
    pub label: Label,
    pub x: f64,
    pub y: f64,
}

/// Resolves the labels' pixel positions; a top-centred label (a title) that
/// would run into a top-left or top-right one (a time stamp) on its row is
/// shifted sideways clear of it, or, when the row is too narrow, moved down
/// below it.
pub(crate) fn place_labels(labels: &[Label], camera: &Camera, w: u32, h: u32) -> Vec<PlacedLabel> {
    let mut placed: Vec<PlacedLabel> = labels
        .iter()
        .filter_map(|l| label_position(l, camera, w, h).map(|(x, y)| PlacedLabel { label: l.clone(), x, y }))
        .collect();
    let header = |p: &PlacedLabel| matches!(p.label.pos, LabelPos::Relative { fy, .. } if fy == 0.0);
    for i in 0..placed.len() {
        if !(header(&placed[i]) && placed[i].label.anchor == Anchor::TopCenter) {
            continue;
        }
        let (tw, th) = text_size(&placed[i].label.text, placed[i].label.size_px);
        let gap = 0.5 * placed[i].label.size_px as f64;
        let (ty0, ty1) = (placed[i].y, placed[i].y + th);
        // Free span on the title's row between the corner labels it meets.
        let (mut lo, mut hi, mut below) = (0.0f64, w as f64, ty0);
        for (j, p) in placed.iter().enumerate() {
            if j == i || !header(p) || !matches!(p.label.anchor, Anchor::TopLeft | Anchor::TopRight) {
                continue;
            }
            let (pw, ph) = text_size(&p.label.text, p.label.size_px);
            if p.y >= ty1 || p.y + ph <= ty0 {
                continue;
            }
            below = below.max(p.y + ph + 0.25 * gap);
            if p.label.anchor == Anchor::TopLeft {
                lo = lo.max(p.x + pw + gap);
            } else {
                hi = hi.min(p.x - pw - gap);
            }
        }
        let x = placed[i].x;
        if hi - lo >= tw {
            placed[i].x = x.clamp(lo + 0.5 * tw, hi - 0.5 * tw);
        } else {
            placed[i].y = below;
        }
    }
    placed
}

/// Fills each colour bar's box with its gradient (s = 0 at the bottom row,
/// 1 at the top) inside a one-pixel dark-grey frame.
pub(crate) fn draw_color_bars(img: &mut RgbaImage, bars: &[crate::scene::ColorBar]) {
    let (w, h) = (img.width() as f64, img.height() as f64);
    for bar in bars {
        let [l, t, r, b] = bar.rect;
        let (x0, x1) = ((l * w).round() as i64, (r * w).round() as i64);
        let (y0, y1) = ((t * h).round() as i64, (b * h).round() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                if x < 0 || y < 0 || x >= img.width() as i64 || y >= img.height() as i64 {
                    continue;
                }
                let edge = x == x0 || x == x1 || y == y0 || y == y1;
                let c = if edge {
                    Color::DARK_GREY
                } else {
                    (bar.colormap)(((y1 - y) as f64 / (y1 - y0 - 1).max(1) as f64) as f32)
                };
                img.put_pixel(x as u32, y as u32, image::Rgba(c.to_rgba8()));
            }
        }
    }
}

pub(crate) fn draw_placed(img: &mut RgbaImage, labels: &[PlacedLabel]) {
    for p in labels {
        let l = &p.label;
        draw_text(img, &l.text, p.x, p.y, l.anchor, l.size_px, l.color, l.background);
    }
}

/// Draws `label` into `img` (an image rendered with `camera`), returning its
/// text box, or `None` when the label is not drawn (behind the camera).
pub fn draw_label(img: &mut RgbaImage, label: &Label, camera: &Camera) -> Option<TextBox> {
    let (x, y) = label_position(label, camera, img.width(), img.height())?;
    Some(draw_text(img, &label.text, x, y, label.anchor, label.size_px, label.color, label.background))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::DrawList;
    use nalgebra::Point3;

    fn boxes(list: &DrawList, w: u32) -> Vec<(f64, f64, f64, f64)> {
        let cam = Camera::planar_xy(Point3::origin(), 1.0);
        place_labels(&list.labels, &cam, w, 200)
            .iter()
            .map(|p| {
                let (tw, th) = text_size(&p.label.text, p.label.size_px);
                let x0 = match p.label.anchor {
                    Anchor::TopCenter => p.x - 0.5 * tw,
                    Anchor::TopRight => p.x - tw,
                    _ => p.x,
                };
                (x0, p.y, x0 + tw, p.y + th)
            })
            .collect()
    }

    fn overlap(a: &(f64, f64, f64, f64), b: &(f64, f64, f64, f64)) -> bool {
        a.0 < b.2 && b.0 < a.2 && a.1 < b.3 && b.1 < a.3
    }

    #[test]
    fn title_keeps_clear_of_the_time_stamp() {
        let mut list = DrawList::new();
        list.title("RR arm: physics (solid) vs model (ghost)", 20.0);
        list.time_stamp(1.25, 16.0);
        // Wide image: the title stays centred on the first row.
        let wide = boxes(&list, 1280);
        assert!(!overlap(&wide[0], &wide[1]));
        assert!(((wide[0].0 + wide[0].2) * 0.5 - 640.0).abs() < 1e-9 && wide[0].1 == 12.0);
        // 480 px: centred it would run into the stamp; shifted left, same row.
        let mid = boxes(&list, 480);
        assert!(!overlap(&mid[0], &mid[1]), "{mid:?}");
        assert!(mid[0].1 == 12.0 && mid[0].0 >= 0.0, "{mid:?}");
        // 320 px: no room on the row; moved below the stamp.
        let narrow = boxes(&list, 320);
        assert!(!overlap(&narrow[0], &narrow[1]), "{narrow:?}");
        assert!(narrow[0].1 >= narrow[1].3, "{narrow:?}");
    }
}
