//! The host's registries, the study's file managers: scene loaders chosen by a file's
//! extension, and the object, map and shader kinds that a crate depending on `strahl-host`
//! adds (its [`Plugin`]), so that `[[objects]] type = "torus"` reads from a scene file in a
//! binary built with it.
//!
//! A registered kind declares its parameters ([`Param`]); the scene file gives them in the
//! object's, map's or material's `params` table, and the loader checks them (each error
//! located at its line and column) and keeps them as a [`Record`]. The pack carries the
//! records, and the plugin builds its kernel [`Extension`] from them in the number type of
//! the render.
//!
//! ```
//! use strahl::extension::{Extension, Lighting};
//! use strahl::{Color, Real};
//! use strahl_host::registry::{Kind, Kinds, Loaders, Param, Plugin, Records};
//!
//! /// Cel shading in `bands` bands of N·L.
//! struct Bands<R>(Vec<R>);
//! impl<R: Real> Extension<R> for Bands<R> {
//!     fn models(&self) -> usize {
//!         self.0.len()
//!     }
//!     fn shade(&self, model: u16, l: &Lighting<R>) -> Color<R> {
//!         let bands = self.0.get(model as usize).copied().unwrap_or(R::ONE);
//!         l.diffuse * ((l.n_dot_l * bands).floor() / bands)
//!     }
//! }
//!
//! /// The parameters of `model = "cel"`: `params = { bands = 4 }`, 3 when not given.
//! const CEL: &[Param] = &[Param::number("bands").or(&[3.0])];
//!
//! struct Cel;
//! impl Plugin for Cel {
//!     type Data<R: Real> = Bands<R>;
//!     fn kinds(&self) -> Kinds {
//!         Kinds {
//!             shaders: vec![Kind::new("cel", CEL)],
//!             ..Kinds::default()
//!         }
//!     }
//!     fn build<R: Real>(&self, records: &Records) -> Result<Bands<R>, strahl::Error> {
//!         Ok(Bands(records.models.iter().map(|r| R::from_f64(r.params[0])).collect()))
//!     }
//! }
//!
//! // `strahl_host::cli::main_with(loaders)` is then the `main` of a `strahl` that reads
//! // `model = "cel"` in a material.
//! let loaders = Loaders::standard().plugin(Cel);
//! assert!(loaders.kinds().shader("cel").is_some());
//! ```

use std::path::Path;

use strahl::extension::{Extension, NoExtension};
use strahl::pack::Seam;
use strahl::Real;

use crate::error::Error;
use crate::scene_file::{Limits, LoadedScene};

/// A parameter of a registered kind: a number (`len` 1) or a list of `len` numbers, with a
/// default or required.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Param {
    /// Its key in the `params` table.
    pub name: &'static str,
    /// How many numbers it holds (1 to 16).
    pub len: usize,
    /// Its value when the table does not give it (`None`: required).
    pub default: Option<&'static [f64]>,
}

impl Param {
    /// A required number.
    pub const fn number(name: &'static str) -> Self {
        Param {
            name,
            len: 1,
            default: None,
        }
    }

    /// A required list of three numbers (a colour or a vector); one number stands for all
    /// three.
    pub const fn vector(name: &'static str) -> Self {
        Param {
            name,
            len: 3,
            default: None,
        }
    }

    /// The same parameter with `default` when it is not given (`default` holds `len`
    /// numbers, or one for all of them).
    pub const fn or(self, default: &'static [f64]) -> Self {
        Param {
            default: Some(default),
            ..self
        }
    }
}

/// A kind a plugin registers: the name a scene file's `type` (objects, maps) or `model`
/// (materials) gives, and its parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kind {
    /// Its name.
    pub name: &'static str,
    /// Its parameters, in the order its [`Record`]s hold them.
    pub params: &'static [Param],
}

impl Kind {
    /// A kind named `name` with `params`.
    pub const fn new(name: &'static str, params: &'static [Param]) -> Self {
        Kind { name, params }
    }
}

/// The kinds a plugin adds, by seam.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Kinds {
    /// Object types (`Shape::Custom`).
    pub objects: Vec<Kind>,
    /// Map types (`Map::Custom`).
    pub maps: Vec<Kind>,
    /// Material models (`Model::Custom`).
    pub shaders: Vec<Kind>,
}

impl Kinds {
    /// The seam's kinds.
    pub fn of(&self, seam: Seam) -> &[Kind] {
        match seam {
            Seam::Shape => &self.objects,
            Seam::Map => &self.maps,
            Seam::Model => &self.shaders,
        }
    }

    /// The object type `name`.
    pub fn object(&self, name: &str) -> Option<&Kind> {
        self.objects.iter().find(|k| k.name == name)
    }

    /// The map type `name`.
    pub fn map(&self, name: &str) -> Option<&Kind> {
        self.maps.iter().find(|k| k.name == name)
    }

    /// The material model `name`.
    pub fn shader(&self, name: &str) -> Option<&Kind> {
        self.shaders.iter().find(|k| k.name == name)
    }

    /// `built_in` and then the seam's registered kinds as a list for a message: "a, b or c".
    pub fn list(&self, seam: Seam, built_in: &[&str]) -> String {
        let names: Vec<&str> = built_in
            .iter()
            .copied()
            .chain(self.of(seam).iter().map(|k| k.name))
            .collect();
        match names.split_last() {
            None => String::new(),
            Some((last, [])) => last.to_string(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        }
    }
}

/// One use of a registered kind in a scene: the kind's name and its parameters' numbers in
/// the order the kind declares them, each list flattened.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The kind's name.
    pub kind: String,
    /// The numbers.
    pub params: Vec<f64>,
}

/// A scene's records by seam: `Shape::Custom(i)` is `shapes[i]`, `Map::Custom(i)` is
/// `maps[i]` and `Model::Custom(i)` is `models[i]`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Records {
    /// Objects' shapes.
    pub shapes: Vec<Record>,
    /// Maps.
    pub maps: Vec<Record>,
    /// Materials' shader models.
    pub models: Vec<Record>,
}

impl Records {
    /// The seam's records.
    pub fn of(&self, seam: Seam) -> &[Record] {
        match seam {
            Seam::Shape => &self.shapes,
            Seam::Map => &self.maps,
            Seam::Model => &self.models,
        }
    }

    /// The seam's records, to add to.
    pub fn of_mut(&mut self, seam: Seam) -> &mut Vec<Record> {
        match seam {
            Seam::Shape => &mut self.shapes,
            Seam::Map => &mut self.maps,
            Seam::Model => &mut self.models,
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty() && self.maps.is_empty() && self.models.is_empty()
    }
}

/// What a crate adds to the host: its kinds, and the kernel extension that renders them,
/// built from a scene's records in each number type.
pub trait Plugin: Sync {
    /// The kernel extension in number type `R`.
    type Data<R: Real>: Extension<R> + Send + Sync;

    /// The kinds it adds.
    fn kinds(&self) -> Kinds;

    /// The extension for a scene's records (each of a kind [`Plugin::kinds`] names, with
    /// the parameters it declares), with `Shape::Custom(i)` rendering `records.shapes[i]`
    /// and so on. A value the number type cannot carry is refused here or in the
    /// extension's `validate`.
    fn build<R: Real>(&self, records: &Records) -> Result<Self::Data<R>, strahl::Error>;
}

/// The plugin that adds nothing: the plain `strahl` binary's.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoPlugin;

impl Plugin for NoPlugin {
    type Data<R: Real> = NoExtension;

    fn kinds(&self) -> Kinds {
        Kinds::default()
    }

    fn build<R: Real>(&self, records: &Records) -> Result<NoExtension, strahl::Error> {
        if records.is_empty() {
            Ok(NoExtension)
        } else {
            Err(strahl::Error::Unsupported)
        }
    }
}

/// What a scene loader is given.
#[derive(Clone, Copy, Debug)]
pub struct Source<'a> {
    /// The file's bytes.
    pub bytes: &'a [u8],
    /// Its path (for messages, and to find the files it names).
    pub path: &'a Path,
    /// The limits to keep.
    pub limits: &'a Limits,
    /// The registered kinds.
    pub kinds: &'a Kinds,
    /// The frame of an animation asked for (`None`: its first, or a still scene).
    pub frame: Option<u32>,
}

/// A scene loader: a file's bytes to a resolved scene.
pub type SceneLoader = fn(&Source<'_>) -> Result<LoadedScene, Error>;

/// The file managers of a host: scene loaders by file extension, and the kinds of one
/// plugin.
pub struct Loaders<P = NoPlugin> {
    plugin: P,
    kinds: Kinds,
    scenes: Vec<(&'static str, SceneLoader)>,
    fallback: SceneLoader,
}

impl Loaders {
    /// The host's own: TOML (`.toml`, and any name no loader claims) and NFF (`.nff`), no
    /// plugin.
    pub fn standard() -> Self {
        Loaders {
            plugin: NoPlugin,
            kinds: Kinds::default(),
            scenes: vec![
                ("toml", crate::scene_file::load_source as SceneLoader),
                ("nff", crate::nff::load_source as SceneLoader),
            ],
            fallback: crate::scene_file::load_source,
        }
    }
}

impl Default for Loaders {
    fn default() -> Self {
        Loaders::standard()
    }
}

impl<P: Plugin> Loaders<P> {
    /// These loaders with `plugin`'s kinds (in place of any plugin before).
    pub fn plugin<Q: Plugin>(self, plugin: Q) -> Loaders<Q> {
        Loaders {
            kinds: plugin.kinds(),
            plugin,
            scenes: self.scenes,
            fallback: self.fallback,
        }
    }

    /// These loaders with `loader` reading files whose name ends in `.extension` (in any
    /// case), in place of the loader that did.
    pub fn scene(mut self, extension: &'static str, loader: SceneLoader) -> Self {
        self.scenes
            .retain(|(e, _)| !e.eq_ignore_ascii_case(extension));
        self.scenes.push((extension, loader));
        self
    }

    /// The plugin.
    pub fn the_plugin(&self) -> &P {
        &self.plugin
    }

    /// The registered kinds.
    pub fn kinds(&self) -> &Kinds {
        &self.kinds
    }

    /// The loader for `path`, by its extension.
    pub fn loader_for(&self, path: &Path) -> SceneLoader {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        self.scenes
            .iter()
            .find(|(e, _)| e.eq_ignore_ascii_case(ext))
            .map_or(self.fallback, |(_, l)| *l)
    }

    /// The extensions with a loader of their own, for messages.
    pub fn extensions(&self) -> Vec<&'static str> {
        self.scenes.iter().map(|(e, _)| *e).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::input::Input;

    /// A loader of the test's own format: refuses every file, naming itself.
    fn refuse(src: &Source<'_>) -> Result<LoadedScene, Error> {
        Err(Error::Usage(format!(
            "{} read by the test loader ({} bytes)",
            src.path.display(),
            src.bytes.len()
        )))
    }

    /// The loader is chosen by the file's extension in any case; a registered one wins over
    /// the host's for its extension, and a name no loader claims is TOML.
    #[test]
    fn loaders_are_chosen_by_extension() {
        let dir = std::env::temp_dir().join(format!("strahl-loaders-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let toml = "[camera]\nposition = [0.0, 0.0, 5.0]\nlook_at = [0.0, 0.0, 0.0]\n";
        let nff = "v\nfrom 0 0 5\nat 0 0 0\nup 0 1 0\nangle 45\nhither 0.1\nresolution 8 6\n";
        let write = |name: &str, text: &str| {
            let p = dir.join(name);
            std::fs::write(&p, text).unwrap();
            p
        };
        let read = |path: &Path, loaders: &Loaders| {
            Input::read_with(Some(path), &Limits::default(), None, loaders)
                .map(|i| match i {
                    Input::Scene(s) => (s.image.width, s.image.height),
                    Input::Pack { .. } => (0, 0),
                })
                .map_err(|e| e.to_string())
        };
        let standard = Loaders::standard();
        assert_eq!(read(&write("a.toml", toml), &standard), Ok((640, 480)));
        assert_eq!(read(&write("a.NFF", nff), &standard), Ok((8, 6)));
        assert_eq!(read(&write("a.scene", toml), &standard), Ok((640, 480)));
        let custom = Loaders::standard()
            .scene("scene", refuse)
            .scene("NFF", refuse);
        assert_eq!(custom.extensions(), ["toml", "scene", "NFF"]);
        for name in ["a.scene", "a.NFF"] {
            let e = read(&dir.join(name), &custom).unwrap_err();
            assert!(
                e.contains(&format!("{name} read by the test loader")),
                "{e}"
            );
        }
        assert_eq!(read(&dir.join("a.toml"), &custom), Ok((640, 480)));
        std::fs::remove_dir_all(&dir).ok();
    }

    /// A kind's list for messages puts the built-in names first, then the registered.
    #[test]
    fn kinds_are_listed_for_messages() {
        let kinds = Kinds {
            maps: vec![Kind::new("marble", &[]), Kind::new("wood", &[])],
            ..Kinds::default()
        };
        assert_eq!(
            kinds.list(Seam::Map, &["solid", "mix"]),
            "solid, mix, marble or wood"
        );
        assert_eq!(kinds.list(Seam::Shape, &["plane"]), "plane");
        assert_eq!(kinds.list(Seam::Model, &[]), "");
        assert!(kinds.map("wood").is_some() && kinds.shader("wood").is_none());
    }
}
