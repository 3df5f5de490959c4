//! What the command line renders: a TOML scene file, a scene pack (the flat binary form the
//! embedded targets read, told apart by its magic bytes, not its name), or the built-in
//! showcase.

use std::path::{Path, PathBuf};

use crate::error::Error;
use crate::registry::{Loaders, Plugin};
use crate::scene_file::{self, Limits, LoadedScene};

/// A scene read for rendering.
pub enum Input {
    /// A scene file (or the showcase), resolved.
    Scene(Box<LoadedScene>),
    /// A scene pack, checked.
    Pack {
        /// Where it was read from.
        path: PathBuf,
        /// Its bytes.
        bytes: Vec<u8>,
    },
}

impl Input {
    /// Reads `path` (the showcase when `None`) within `limits`; `frame` picks a frame of an
    /// animated scene (its first when `None`).
    pub fn read(path: Option<&Path>, limits: &Limits, frame: Option<u32>) -> Result<Self, Error> {
        Self::read_with(path, limits, frame, &Loaders::standard())
    }

    /// [`Input::read`] with the scene loaders and kinds of `loaders`: the loader is chosen
    /// by the file's extension.
    pub fn read_with<P: Plugin>(
        path: Option<&Path>,
        limits: &Limits,
        frame: Option<u32>,
        loaders: &Loaders<P>,
    ) -> Result<Self, Error> {
        let Some(path) = path else {
            if let Some(k) = frame {
                return Err(Error::Usage(format!(
                    "--frame {k}: the built-in showcase is not an animation"
                )));
            }
            let showcase = Path::new("<built-in showcase>");
            return scene_file::parse(scene_file::SHOWCASE, showcase, limits)
                .map(|s| Input::Scene(Box::new(s)));
        };
        let bytes = scene_file::read_bounded(
            path,
            limits.max_scene_bytes,
            "the scene file",
            "--max-scene-bytes",
        )?;
        if !bytes.starts_with(strahl::pack::MAGIC) {
            return scene_file::from_bytes_with(&bytes, path, limits, frame, loaders)
                .map(|s| Input::Scene(Box::new(s)));
        }
        if let Some(k) = frame {
            return Err(Error::Usage(format!(
                "--frame {k}: {} is a scene pack, which holds one frame (pack a frame with \
                 `strahl pack SCENE --frame K`)",
                path.display()
            )));
        }
        let p = strahl::pack::Pack::parse(&bytes).map_err(|e| Error::Referenced {
            location: None,
            path: path.to_path_buf(),
            message: format!("cannot read the scene pack: {e}"),
        })?;
        let (w, h) = p.size();
        let pixels = w as u64 * h as u64;
        if pixels > limits.max_pixels {
            return Err(Error::limit(
                format!("the pack's {w} x {h} = {pixels} pixels"),
                format!("{} pixels", limits.max_pixels),
                "--max-pixels",
            ));
        }
        let triangles = p.counts().triangles as u64;
        if triangles > limits.max_triangles {
            return Err(Error::limit(
                format!("the pack's {triangles} triangles"),
                format!("{} triangles", limits.max_triangles),
                "--max-triangles",
            ));
        }
        Ok(Input::Pack {
            path: path.to_path_buf(),
            bytes,
        })
    }

    /// How many frames, when the scene is an animation.
    pub fn frames(&self) -> Option<u32> {
        match self {
            Input::Scene(s) => s.frames,
            Input::Pack { .. } => None,
        }
    }

    /// Where the scene came from.
    pub fn path(&self) -> &Path {
        match self {
            Input::Scene(s) => &s.path,
            Input::Pack { path, .. } => path,
        }
    }

    /// The scene as a pack, taken out of the input: a pack's own bytes are moved, a scene's
    /// are written and its meshes, textures and objects dropped (the pack holds them; the
    /// objects' offsets and the materials stay, for messages).
    pub fn take_pack(&mut self) -> Result<Vec<u8>, Error> {
        match self {
            Input::Scene(s) => {
                let bytes = crate::pack::encode(s)?;
                s.meshes = Vec::new();
                s.textures = Vec::new();
                s.object_offsets = s.objects.iter().map(|o| o.at).collect();
                s.objects = Vec::new();
                Ok(bytes)
            }
            Input::Pack { bytes, .. } => Ok(std::mem::take(bytes)),
        }
    }

    /// The files the scene reads besides itself (meshes and textures), which no output may
    /// replace.
    pub fn inputs(&self) -> Vec<PathBuf> {
        let mut files = vec![self.path().to_path_buf()];
        if let Input::Scene(s) = self {
            files.extend(s.files.iter().cloned());
        }
        files
    }
}
