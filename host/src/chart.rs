//! The pictures the host draws with tiny-skia: the comparison heatmap and the time-against-
//! error chart. Text is the public-domain 8×8 bitmap font of the `font8x8` crate.

use tiny_skia::{Color, FillRule, Paint, PathBuilder, Pixmap, Rect, Stroke, Transform};

use crate::error::Error;

/// A pixmap with the few drawing helpers the charts need.
pub struct Canvas {
    /// The pixels.
    pub pixmap: Pixmap,
}

fn paint(c: [u8; 3]) -> Paint<'static> {
    let mut p = Paint::default();
    p.set_color(Color::from_rgba8(c[0], c[1], c[2], 255));
    p.anti_alias = true;
    p
}

impl Canvas {
    /// A canvas filled with `background`.
    pub fn new(width: u32, height: u32, background: [u8; 3]) -> Result<Self, Error> {
        let mut pixmap = Pixmap::new(width, height)
            .ok_or_else(|| Error::Usage(format!("cannot make a {width}x{height} picture")))?;
        pixmap.fill(Color::from_rgba8(
            background[0],
            background[1],
            background[2],
            255,
        ));
        Ok(Canvas { pixmap })
    }

    /// A filled rectangle.
    pub fn rect(&mut self, x: f32, y: f32, w: f32, h: f32, c: [u8; 3]) {
        if let Some(r) = Rect::from_xywh(x, y, w.max(0.5), h.max(0.5)) {
            self.pixmap
                .fill_rect(r, &paint(c), Transform::identity(), None);
        }
    }

    /// A polyline of `width` pixels.
    pub fn line(&mut self, points: &[(f32, f32)], width: f32, c: [u8; 3]) {
        let mut pb = PathBuilder::new();
        for (i, &(x, y)) in points.iter().enumerate() {
            if i == 0 {
                pb.move_to(x, y);
            } else {
                pb.line_to(x, y);
            }
        }
        if let Some(path) = pb.finish() {
            let stroke = Stroke {
                width,
                ..Stroke::default()
            };
            self.pixmap
                .stroke_path(&path, &paint(c), &stroke, Transform::identity(), None);
        }
    }

    /// A filled circle.
    pub fn dot(&mut self, x: f32, y: f32, r: f32, c: [u8; 3]) {
        if let Some(path) = PathBuilder::from_circle(x, y, r) {
            self.pixmap.fill_path(
                &path,
                &paint(c),
                FillRule::Winding,
                Transform::identity(),
                None,
            );
        }
    }

    /// Text in the 8×8 font at `scale` pixels per font pixel, top-left at (x, y).
    pub fn text(&mut self, x: f32, y: f32, scale: f32, c: [u8; 3], s: &str) {
        for (i, ch) in s.chars().enumerate() {
            let glyph = font8x8::legacy::BASIC_LEGACY
                .get(ch as usize)
                .copied()
                .unwrap_or([0; 8]);
            let gx = x + i as f32 * 8.0 * scale;
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..8 {
                    if bits & (1 << col) != 0 {
                        self.rect(
                            gx + col as f32 * scale,
                            y + row as f32 * scale,
                            scale,
                            scale,
                            c,
                        );
                    }
                }
            }
        }
    }

    /// Copies an RGBA8 image (straight alpha, drawn opaque) to (x, y).
    pub fn image(&mut self, x: u32, y: u32, w: u32, h: u32, rgba: &[u8]) {
        let (cw, ch) = (self.pixmap.width(), self.pixmap.height());
        let data = self.pixmap.data_mut();
        for j in 0..h.min(ch.saturating_sub(y)) {
            for i in 0..w.min(cw.saturating_sub(x)) {
                let s = ((j * w + i) * 4) as usize;
                let d = (((y + j) * cw + x + i) * 4) as usize;
                if let (Some(src), Some(dst)) = (rgba.get(s..s + 3), data.get_mut(d..d + 4)) {
                    dst[..3].copy_from_slice(src);
                    dst[3] = 255;
                }
            }
        }
    }

    /// Writes the canvas as a PNG, atomically.
    pub fn save(&self, path: &std::path::Path) -> Result<(), Error> {
        // tiny-skia stores premultiplied RGBA; everything drawn here is opaque, so it is plain.
        crate::png::write_rgba(
            path,
            self.pixmap.width(),
            self.pixmap.height(),
            self.pixmap.data(),
        )
    }
}

/// The error colour scale: black at 0, through blue and red, to yellow at `max`.
fn error_colour(d: f32, max: f32) -> [u8; 3] {
    let t = (d / max).clamp(0.0, 1.0);
    let stops = [
        [0.0, 0.0, 0.0],
        [40.0, 60.0, 220.0],
        [230.0, 40.0, 40.0],
        [255.0, 240.0, 60.0],
    ];
    let f = t * 3.0;
    let i = (f as usize).min(2);
    let u = f - i as f32;
    let (a, b) = (stops[i], stops[i + 1]);
    [0, 1, 2].map(|k| (a[k] + (b[k] - a[k]) * u) as u8)
}

/// The scale (1 to 1.5 of the 8-pixel font) and text of a title that fits `width` pixels.
fn fit_title(title: &str, width: u32) -> (f32, String) {
    let n = title.chars().count().max(1);
    let scale = (width as f32 / (8.0 * n as f32)).clamp(1.0, 1.5);
    let room = (width as f32 / (8.0 * scale)) as usize;
    if n <= room {
        (scale, title.to_string())
    } else {
        let kept: String = title.chars().take(room.saturating_sub(2)).collect();
        (scale, kept + "..")
    }
}

/// A, B and their difference (largest channel, in 1/255) side by side, with a legend.
pub fn heatmap(
    a: &[u8],
    b: &[u8],
    width: u32,
    height: u32,
    title_a: &str,
    title_b: &str,
) -> Result<Canvas, Error> {
    let pad = 8;
    let head = 24;
    let legend = 56;
    let w = 3 * width + 4 * pad;
    let h = height + head + legend + pad;
    let mut c = Canvas::new(w, h, [245, 245, 245])?;
    let max = 32.0;
    let mut err = vec![0u8; (width * height * 4) as usize];
    for (i, (pa, pb)) in a.chunks_exact(4).zip(b.chunks_exact(4)).enumerate() {
        let d = (0..3).map(|k| pa[k].abs_diff(pb[k])).max().unwrap_or(0);
        let col = error_colour(d as f32, max);
        err[i * 4..i * 4 + 3].copy_from_slice(&col);
        err[i * 4 + 3] = 255;
    }
    let dark = [20, 20, 20];
    for (k, (img, label)) in [
        (a, title_a),
        (b, title_b),
        (&err[..], "|A - B|, largest channel"),
    ]
    .into_iter()
    .enumerate()
    {
        let x = pad + k as u32 * (width + pad);
        // Each title stays over its own panel: smaller, then shortened, if it is too long.
        let (scale, title) = fit_title(label, width);
        c.text(x as f32, 6.0, scale, dark, &title);
        c.image(x, head, width, height, img);
    }
    // Legend: the colour bar with its scale.
    let y = (head + height + 12) as f32;
    let x0 = (2 * width + 3 * pad) as f32;
    let bar = width as f32;
    for i in 0..width {
        let v = i as f32 / bar * max;
        c.rect(x0 + i as f32, y, 1.0, 14.0, error_colour(v, max));
    }
    for (v, label) in [
        (0.0, "0"),
        (1.0, "1"),
        (8.0, "8"),
        (16.0, "16"),
        (32.0, "32+/255"),
    ] {
        let x = x0 + v / max * (bar - 1.0);
        c.rect(x, y + 14.0, 1.0, 5.0, dark);
        c.text(
            (x - 4.0).min(x0 + bar - 8.0 * label.len() as f32),
            y + 22.0,
            1.0,
            dark,
            label,
        );
    }
    Ok(c)
}

/// One point of a time-against-error chart.
#[derive(Clone, Debug)]
pub struct Point {
    /// Series name (the precision).
    pub series: String,
    /// A short label (spp).
    pub label: String,
    /// Seconds.
    pub seconds: f64,
    /// PSNR in dB against the reference (may be infinite).
    pub psnr_db: f64,
}

/// Time (log axis) against PSNR, a marker colour per series, the Pareto front drawn.
pub fn time_error_chart(title: &str, points: &[Point]) -> Result<Canvas, Error> {
    let (w, h) = (720u32, 480u32);
    let (left, right, top, bottom) = (70.0f32, 150.0f32, 40.0f32, 50.0f32);
    let mut c = Canvas::new(w, h, [255, 255, 255])?;
    let dark = [30, 30, 30];
    let grey = [215, 215, 215];
    c.text(left, 12.0, 1.5, dark, title);
    let finite: Vec<f64> = points
        .iter()
        .map(|p| p.psnr_db)
        .filter(|v| v.is_finite())
        .collect();
    let lo_t = points
        .iter()
        .map(|p| p.seconds)
        .fold(f64::MAX, f64::min)
        .max(1e-6);
    let hi_t = points
        .iter()
        .map(|p| p.seconds)
        .fold(0.0, f64::max)
        .max(lo_t * 1.01);
    let (lx0, lx1) = (
        (lo_t.log10()).floor(),
        (hi_t.log10()).ceil().max(lo_t.log10().floor() + 1.0),
    );
    let lo_p = finite.iter().copied().fold(f64::MAX, f64::min).min(60.0);
    let hi_p = finite.iter().copied().fold(0.0, f64::max).max(lo_p + 1.0);
    let (py0, py1) = ((lo_p / 5.0).floor() * 5.0, (hi_p / 5.0).ceil() * 5.0 + 5.0);
    let pw = w as f32 - left - right;
    let ph = h as f32 - top - bottom;
    let xs = |t: f64| left + ((t.max(1e-9).log10() - lx0) / (lx1 - lx0)) as f32 * pw;
    let ys = |p: f64| {
        let p = if p.is_finite() { p } else { py1 };
        top + ph - ((p - py0) / (py1 - py0)) as f32 * ph
    };
    // Grid and axes with numbers.
    let mut e = lx0;
    while e <= lx1 + 1e-9 {
        let x = xs(10f64.powf(e));
        c.line(&[(x, top), (x, top + ph)], 1.0, grey);
        let label = if e >= 0.0 {
            format!("{}s", 10f64.powf(e))
        } else {
            format!("1e{e}s")
        };
        c.text(x - 12.0, top + ph + 8.0, 1.0, dark, &label);
        e += 1.0;
    }
    let mut p = py0;
    while p <= py1 + 1e-9 {
        let y = ys(p);
        c.line(&[(left, y), (left + pw, y)], 1.0, grey);
        c.text(left - 44.0, y - 4.0, 1.0, dark, &format!("{p:.0}"));
        p += 5.0;
    }
    c.line(
        &[(left, top), (left, top + ph), (left + pw, top + ph)],
        1.5,
        dark,
    );
    c.text(
        left + pw / 2.0 - 120.0,
        h as f32 - 22.0,
        1.5,
        dark,
        "render time (log)",
    );
    c.text(8.0, top - 14.0, 1.0, dark, "PSNR dB");
    // Pareto front: points no other point beats on both time and error.
    let mut front: Vec<&Point> = points
        .iter()
        .filter(|a| {
            !points.iter().any(|b| {
                b.seconds < a.seconds && b.psnr_db >= a.psnr_db
                    || b.seconds <= a.seconds && b.psnr_db > a.psnr_db
            })
        })
        .collect();
    front.sort_by(|a, b| a.seconds.total_cmp(&b.seconds));
    let line: Vec<(f32, f32)> = front
        .iter()
        .map(|p| (xs(p.seconds), ys(p.psnr_db)))
        .collect();
    c.line(&line, 2.0, [120, 120, 120]);
    let colours = [[200, 40, 40], [40, 110, 200], [40, 160, 70], [150, 60, 170]];
    let mut series: Vec<&str> = Vec::new();
    for p in points {
        if !series.contains(&p.series.as_str()) {
            series.push(&p.series);
        }
    }
    for p in points {
        let k = series.iter().position(|s| *s == p.series).unwrap_or(0);
        let (x, y) = (xs(p.seconds), ys(p.psnr_db));
        c.dot(x, y, 5.0, colours[k % colours.len()]);
        c.text(x + 7.0, y - 10.0, 1.0, dark, &p.label);
    }
    for (k, s) in series.iter().enumerate() {
        let y = top + 10.0 + k as f32 * 20.0;
        c.dot(left + pw + 20.0, y + 4.0, 5.0, colours[k % colours.len()]);
        c.text(left + pw + 32.0, y, 1.5, dark, s);
    }
    c.text(
        left + pw + 14.0,
        top + 10.0 + series.len() as f32 * 20.0 + 6.0,
        1.0,
        [120, 120, 120],
        "-- Pareto",
    );
    Ok(c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn titles_fit_their_panel() {
        assert_eq!(fit_title("A: a.png", 160), (1.5, "A: a.png".to_string()));
        let (scale, t) = fit_title("A: whitted-fixed-old-and-long.png", 160);
        assert!(scale >= 1.0 && t.chars().count() as f32 * 8.0 * scale <= 160.0);
        let (scale, t) = fit_title(&"x".repeat(100), 160);
        assert_eq!((scale, t.chars().count()), (1.0, 20));
        assert!(t.ends_with(".."));
    }
}
