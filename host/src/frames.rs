//! Which frames of an animated scene a command renders, and the files they are written to:
//! frame K of `NAME.EXT` goes to `NAME_000K.EXT` (four digits at least), whether it is
//! rendered alone (`--frame K`), in a range (`--frames A..B`) or with all the others.

use std::path::{Path, PathBuf};

use crate::error::Error;

/// Parses `A..B`, the frames A to B with both ends included.
pub fn parse_range(s: &str) -> Result<[u32; 2], String> {
    let bad =
        || format!("frames are FIRST..LAST (both included, from 1), such as 1..48, not `{s}`");
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let n = |v: &str| {
        v.trim()
            .parse::<u32>()
            .ok()
            .filter(|&n| n > 0)
            .ok_or_else(bad)
    };
    let (a, b) = (n(a)?, n(b)?);
    if a > b {
        return Err(format!("frames {a}..{b}: the first comes after the last"));
    }
    Ok([a, b])
}

/// The frames to render of a scene with `frames` frames (`None`: a still scene), given
/// `--frame` and `--frames`: every frame of an animation unless they pick some; a still
/// scene has one image and takes neither.
pub fn wanted(
    frames: Option<u32>,
    frame: Option<u32>,
    range: Option<[u32; 2]>,
    scene: &Path,
) -> Result<Vec<Option<u32>>, Error> {
    let Some(n) = frames else {
        return match (frame, range) {
            (None, None) => Ok(vec![None]),
            _ => Err(Error::Usage(format!(
                "{} is not an animation (it has no [animation] section): render it without \
                 --frame or --frames",
                scene.display()
            ))),
        };
    };
    let [a, b] = match (frame, range) {
        (Some(k), _) => [k, k],
        (None, Some(r)) => r,
        (None, None) => [1, n],
    };
    if a == 0 || b > n {
        return Err(Error::Usage(format!(
            "frames {a} to {b}: {} has frames 1 to {n}",
            scene.display()
        )));
    }
    Ok((a..=b).map(Some).collect())
}

/// The file frame `frame` is written to: `path` with `_NNNN` before its extension, or `path`
/// itself for a still scene (`None`).
pub fn numbered(path: &Path, frame: Option<u32>) -> PathBuf {
    let Some(k) = frame else {
        return path.to_path_buf();
    };
    let stem = path
        .file_stem()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let name = match path.extension() {
        Some(e) => format!("{stem}_{k:04}.{}", e.to_string_lossy()),
        None => format!("{stem}_{k:04}"),
    };
    path.with_file_name(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_both_ends() {
        assert_eq!(parse_range("1..48"), Ok([1, 48]));
        assert_eq!(parse_range("7..7"), Ok([7, 7]));
        for bad in ["", "3", "0..4", "5..2", "a..b", "1...4", "1..-2"] {
            assert!(parse_range(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn frames_are_numbered_before_the_extension() {
        let p = Path::new("out/anim.png");
        assert_eq!(numbered(p, Some(3)), Path::new("out/anim_0003.png"));
        assert_eq!(numbered(p, Some(12345)), Path::new("out/anim_12345.png"));
        assert_eq!(numbered(p, None), p);
        assert_eq!(numbered(Path::new("f"), Some(1)), Path::new("f_0001"));
    }

    #[test]
    fn every_frame_unless_some_are_picked() {
        let s = Path::new("s.toml");
        assert_eq!(
            wanted(Some(3), None, None, s).unwrap(),
            [Some(1), Some(2), Some(3)]
        );
        assert_eq!(wanted(Some(3), Some(2), None, s).unwrap(), [Some(2)]);
        assert_eq!(
            wanted(Some(9), None, Some([4, 5]), s).unwrap(),
            [Some(4), Some(5)]
        );
        assert_eq!(wanted(None, None, None, s).unwrap(), [None]);
        assert!(wanted(None, Some(1), None, s).is_err());
        assert!(wanted(Some(3), Some(4), None, s).is_err());
        assert!(wanted(Some(3), None, Some([2, 4]), s).is_err());
    }
}
