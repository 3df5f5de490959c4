//! Image comparison: RMSE, PSNR, the largest error and the share of pixels off by more than
//! 1/255 and 8/255 (largest colour channel), over the whole image or a region.

use serde::Serialize;

/// How two RGBA8 images differ in colour (alpha is not compared).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Root mean square error over the colour channels, in units of 1/255.
    pub rmse: f64,
    /// Peak signal-to-noise ratio in dB (infinite for equal images).
    pub psnr_db: f64,
    /// Largest channel difference, in units of 1/255.
    pub max_abs: u8,
    /// Share of pixels whose largest channel difference exceeds 1/255.
    pub frac_over_1: f64,
    /// Share over 8/255.
    pub frac_over_8: f64,
    /// Mean signed difference per channel (A − B), in units of 1/255: the bias.
    pub mean_diff: [f64; 3],
}

/// A rectangle of pixels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// Left.
    pub x: u32,
    /// Top.
    pub y: u32,
    /// Width.
    pub width: u32,
    /// Height.
    pub height: u32,
}

impl std::str::FromStr for Region {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let v: Vec<u32> = s
            .split(',')
            .map(|p| p.trim().parse::<u32>())
            .collect::<Result<_, _>>()
            .map_err(|_| format!("a region is x,y,width,height in pixels, not `{s}`"))?;
        match v[..] {
            [x, y, width, height] if width > 0 && height > 0 => Ok(Region {
                x,
                y,
                width,
                height,
            }),
            _ => Err(format!(
                "a region is x,y,width,height with a positive size, not `{s}`"
            )),
        }
    }
}

/// Compares `a` and `b` (both `width` × `height` RGBA8) over `region` (the whole image if
/// `None`). Returns `None` when the region is empty or outside the image.
pub fn compare(
    a: &[u8],
    b: &[u8],
    width: u32,
    height: u32,
    region: Option<Region>,
) -> Option<Metrics> {
    let r = region.unwrap_or(Region {
        x: 0,
        y: 0,
        width,
        height,
    });
    let x1 = (r.x.checked_add(r.width)?).min(width);
    let y1 = (r.y.checked_add(r.height)?).min(height);
    if r.x >= x1
        || r.y >= y1
        || a.len() != b.len()
        || a.len() != width as usize * height as usize * 4
    {
        return None;
    }
    let (mut sq, mut n, mut over1, mut over8, mut max_abs) = (0f64, 0usize, 0usize, 0usize, 0u8);
    let mut sum = [0f64; 3];
    for y in r.y..y1 {
        for x in r.x..x1 {
            let i = (y as usize * width as usize + x as usize) * 4;
            let mut m = 0u8;
            for c in 0..3 {
                let d = a[i + c] as f64 - b[i + c] as f64;
                sq += d * d;
                sum[c] += d;
                m = m.max(a[i + c].abs_diff(b[i + c]));
            }
            over1 += (m > 1) as usize;
            over8 += (m > 8) as usize;
            max_abs = max_abs.max(m);
            n += 1;
        }
    }
    let mse = sq / (n * 3) as f64;
    Some(Metrics {
        rmse: mse.sqrt(),
        psnr_db: if mse == 0.0 {
            f64::INFINITY
        } else {
            10.0 * (255.0f64 * 255.0 / mse).log10()
        },
        max_abs,
        frac_over_1: over1 as f64 / n as f64,
        frac_over_8: over8 as f64 / n as f64,
        mean_diff: sum.map(|s| s / n as f64),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_images_have_infinite_psnr_and_no_error() {
        let a = vec![7u8; 4 * 4 * 4];
        let m = compare(&a, &a, 4, 4, None).expect("metrics");
        assert_eq!(m.rmse, 0.0);
        assert!(m.psnr_db.is_infinite());
        assert_eq!(m.frac_over_1, 0.0);
    }

    #[test]
    fn one_pixel_off_is_counted_in_the_right_buckets() {
        let a = vec![100u8; 2 * 2 * 4];
        let mut b = a.clone();
        b[0] = 110; // 10/255 off in red on pixel (0, 0)
        b[4 + 1] = 102; // 2/255 off in green on pixel (1, 0)
        let m = compare(&a, &b, 2, 2, None).expect("metrics");
        assert_eq!(m.max_abs, 10);
        assert_eq!(m.frac_over_8, 0.25);
        assert_eq!(m.frac_over_1, 0.5);
        assert!((m.rmse - ((100.0 + 4.0) / 12.0f64).sqrt()).abs() < 1e-12);
        let only_second = compare(
            &a,
            &b,
            2,
            2,
            Some(Region {
                x: 1,
                y: 0,
                width: 1,
                height: 1,
            }),
        )
        .expect("metrics");
        assert_eq!(only_second.max_abs, 2);
        assert!(compare(
            &a,
            &b,
            2,
            2,
            Some(Region {
                x: 5,
                y: 0,
                width: 1,
                height: 1
            })
        )
        .is_none());
        assert!("1,2,3".parse::<Region>().is_err());
        assert_eq!(
            "1,2,3,4".parse::<Region>(),
            Ok(Region {
                x: 1,
                y: 2,
                width: 3,
                height: 4
            })
        );
    }
}
