//! Textures from PNG or JPEG, decoded to RGBA8 (sRGB) for the kernel's bitmap map.

use std::path::Path;

use crate::error::Error;

/// A decoded image.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// RGBA8, row-major from the top.
    pub rgba: Vec<u8>,
}

/// Loads a PNG or JPEG.
pub fn load(path: &Path) -> Result<Texture, Error> {
    let img = image::open(path).map_err(|e| Error::Referenced {
        location: None,
        path: path.to_path_buf(),
        message: match e {
            image::ImageError::IoError(io) => format!("cannot read the texture: {io}"),
            other => format!("cannot decode the texture: {other}"),
        },
    })?;
    let rgba = img.to_rgba8();
    Ok(Texture {
        width: rgba.width(),
        height: rgba.height(),
        rgba: rgba.into_raw(),
    })
}
