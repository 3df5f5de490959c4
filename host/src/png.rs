//! PNG files in and out, for tests, goldens and charts (the command line's outputs go
//! through [`crate::output`], which checks them first).

use std::path::Path;

use crate::error::Error;
use crate::output::{self, ImageFormat};

/// Writes RGBA8 pixels as a PNG at `path`, atomically: a failure leaves the old file.
pub fn write_rgba(path: &Path, width: u32, height: u32, rgba: &[u8]) -> Result<(), Error> {
    let bytes = ImageFormat::Png.encode(width, height, rgba)?;
    output::write_one(path, "the PNG", &[], &bytes)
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
