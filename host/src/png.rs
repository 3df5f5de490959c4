//! PNG output that never leaves a broken file: write a temporary file beside the target,
//! then rename it into place.

use std::path::Path;

use crate::error::Error;

/// Writes RGBA8 pixels as a PNG at `path`, atomically.
pub fn write_rgba(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), Error> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("out.png");
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let io = |what: &'static str, p: &Path| {
        let p = p.to_path_buf();
        move |source: std::io::Error| Error::Io {
            path: p,
            what,
            source,
        }
    };
    let img = image::RgbaImage::from_raw(width, height, rgba.to_vec())
        .ok_or_else(|| Error::Usage("pixel buffer does not match the image size".into()))?;
    if let Err(e) = img.save_with_format(&tmp, image::ImageFormat::Png) {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::Io {
            path: path.to_path_buf(),
            what: "write the PNG",
            source: std::io::Error::other(e.to_string()),
        });
    }
    std::fs::rename(&tmp, path).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        io("move the finished PNG into place", path)(e)
    })
}

/// Reads a PNG (or any format `image` knows) as RGBA8.
pub fn read_rgba(path: &Path) -> Result<(u32, u32, Vec<u8>), Error> {
    let img = image::open(path).map_err(|e| Error::Referenced {
        location: None,
        path: path.to_path_buf(),
        message: format!("cannot read the image: {e}"),
    })?;
    let img = img.to_rgba8();
    Ok((img.width(), img.height(), img.into_raw()))
}
