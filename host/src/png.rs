//! PNG output that never leaves a broken file: write a temporary file beside the target,
//! then rename it into place.

use std::path::Path;

use crate::error::Error;

/// Writes a file atomically: `write` fills a temporary file beside `path`, which is then
/// renamed into place; on any failure the temporary file is removed and `path` is untouched.
pub fn write_atomic(
    path: &Path,
    what: &'static str,
    write: impl FnOnce(&Path) -> std::io::Result<()>,
) -> Result<(), Error> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    let result = write(&tmp).and_then(|()| std::fs::rename(&tmp, path));
    result.map_err(|source| {
        let _ = std::fs::remove_file(&tmp);
        Error::Io {
            path: path.to_path_buf(),
            what,
            source,
        }
    })
}

/// Writes RGBA8 pixels as a PNG at `path`, atomically.
pub fn write_rgba(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), Error> {
    let img = image::RgbaImage::from_raw(width, height, rgba.to_vec())
        .ok_or_else(|| Error::Usage("pixel buffer does not match the image size".into()))?;
    write_atomic(path, "write the PNG", |tmp| {
        img.save_with_format(tmp, image::ImageFormat::Png)
            .map_err(|e| std::io::Error::other(e.to_string()))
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
