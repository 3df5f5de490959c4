//! Textures from PNG or JPEG, decoded to RGBA8 (sRGB) for the kernel's bitmap map, each file
//! read once however many maps name it, and none decoded past the pixel limits.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::scene_file::Limits;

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

/// The textures of one scene: each file decoded once (files are told apart by their
/// canonical path, so two spellings of one file share it), within
/// [`Limits::max_texture_pixels`] each and [`Limits::max_total_texture_pixels`] together.
#[derive(Debug)]
pub struct Textures {
    list: Vec<Texture>,
    by_file: HashMap<PathBuf, usize>,
    total_pixels: u64,
    max_pixels: u64,
    max_total_pixels: u64,
}

impl Textures {
    /// An empty store under `limits`.
    pub fn new(limits: &Limits) -> Self {
        Textures {
            list: Vec::new(),
            by_file: HashMap::new(),
            total_pixels: 0,
            max_pixels: limits.max_texture_pixels,
            max_total_pixels: limits.max_total_texture_pixels,
        }
    }

    /// The index of the texture in `path`, decoded on first use.
    pub fn load(&mut self, path: &Path) -> Result<usize, Error> {
        let key = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        if let Some(&i) = self.by_file.get(&key) {
            return Ok(i);
        }
        let refer = |message: String| Error::Referenced {
            location: None,
            path: path.to_path_buf(),
            message,
        };
        let fail = |e: image::ImageError| match e {
            image::ImageError::IoError(io) => refer(format!("cannot read the texture: {io}")),
            other => refer(format!("cannot decode the texture: {other}")),
        };
        // One open: the header is read first, and the size checked before a single pixel
        // is allocated.
        let mut decoder = image::ImageReader::open(path)
            .and_then(|r| r.with_guessed_format())
            .map_err(|e| refer(format!("cannot read the texture: {e}")))?
            .into_decoder()
            .map_err(fail)?;
        let (w, h) = image::ImageDecoder::dimensions(&decoder);
        let pixels = w as u64 * h as u64;
        if pixels > self.max_pixels {
            return Err(Error::limit(
                format!("texture {} ({w} x {h} = {pixels} pixels)", path.display()),
                format!("{} pixels per texture", self.max_pixels),
                "--max-texture-pixels",
            ));
        }
        if self.total_pixels + pixels > self.max_total_pixels {
            return Err(Error::limit(
                format!(
                    "texture {} ({pixels} pixels) with the {} before it",
                    path.display(),
                    self.total_pixels
                ),
                format!("{} texture pixels in all", self.max_total_pixels),
                "--max-total-texture-pixels",
            ));
        }
        // The decoder may allocate no more than the header promised (RGBA16 and a copy),
        // so a file that lies about its size fails here instead of exhausting memory.
        let mut bounds = image::Limits::default();
        bounds.max_image_width = Some(w);
        bounds.max_image_height = Some(h);
        bounds.max_alloc = Some(pixels.saturating_mul(16).saturating_add(1 << 20));
        image::ImageDecoder::set_limits(&mut decoder, bounds).map_err(fail)?;
        let img = image::DynamicImage::from_decoder(decoder).map_err(fail)?;
        let rgba = img.into_rgba8();
        self.total_pixels += pixels;
        self.list.push(Texture {
            width: rgba.width(),
            height: rgba.height(),
            rgba: rgba.into_raw(),
        });
        self.by_file.insert(key, self.list.len() - 1);
        Ok(self.list.len() - 1)
    }

    /// The files read, one per texture.
    pub fn files(&self) -> impl Iterator<Item = &Path> {
        self.by_file.keys().map(PathBuf::as_path)
    }

    /// The decoded textures, in the order they were first loaded.
    pub fn into_vec(self) -> Vec<Texture> {
        self.list
    }
}
