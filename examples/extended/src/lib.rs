//! # The host side of an extension
//!
//! `strahl-extension` adds a torus, a marble map and a toon shader to the kernel; this crate
//! registers them with the host ([`strahl_host::registry`]), so that a `strahl` built with
//! it reads them from scene files:
//!
//! ```toml
//! [maps.stone]
//! type = "marble"
//! params = { base = [0.85, 0.85, 0.8], vein = [0.25, 0.3, 0.45] }
//!
//! [materials.cel]
//! model = "toon"
//! params = { bands = 3 }
//!
//! [[objects]]
//! type = "torus"
//! params = { major = 0.7, minor = 0.25 }
//! material = "cel"
//! ```
//!
//! `cargo run --release -p strahl-extended -- render examples/extended/scenes/demo.toml -o
//! demo.png` renders the extension's demo scene from its scene file.
//!
//! ```
//! use strahl_host::registry::Plugin;
//! let kinds = strahl_extended::Kit.kinds();
//! assert!(kinds.object("torus").is_some() && kinds.map("marble").is_some());
//! assert!(kinds.shader("toon").is_some());
//! ```

use strahl::extension::{Extension, Lighting};
use strahl::geom::ray::{Hit, Ray};
use strahl::geom::{Aabb, Vec3};
use strahl::map::MapContext;
use strahl::shape::Candidate;
use strahl::{Color, Error, Real};
use strahl_extension::{Extras, Marble, Toon, Torus};
use strahl_host::compare::Region;
use strahl_host::registry::{Kind, Kinds, Loaders, Param, Plugin, Record, Records};
use strahl_host::render::{self, RenderOptions, Rendered};

/// `type = "torus"`: the radius of the centre circle and of the tube.
const TORUS: &[Param] = &[Param::number("major"), Param::number("minor")];

/// `type = "marble"`: the stone's and the veins' colours, vein bands per unit and how far
/// the turbulence bends them.
const MARBLE: &[Param] = &[
    Param::vector("base"),
    Param::vector("vein"),
    Param::number("frequency").or(&[2.0]),
    Param::number("turbulence").or(&[1.5]),
];

/// `model = "toon"`: bands of light between dark and full.
const TOON: &[Param] = &[Param::number("bands").or(&[3.0])];

/// The plugin: the kinds of `strahl-extension`, and the extension built from a scene's
/// records of them.
#[derive(Clone, Copy, Debug, Default)]
pub struct Kit;

/// What [`Kit`] builds for one number type: every record's torus, marble and toon shader,
/// owned, lent to the kernel as [`Extras`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KitData<R> {
    /// `Shape::Custom(i)`.
    pub tori: Vec<Torus<R>>,
    /// `Map::Custom(i)`.
    pub marbles: Vec<Marble<R>>,
    /// `Model::Custom(i)`.
    pub toons: Vec<Toon>,
}

impl<R: Real> KitData<R> {
    fn extras(&self) -> Extras<'_, R> {
        Extras {
            tori: &self.tori,
            marbles: &self.marbles,
            toons: &self.toons,
        }
    }
}

/// The record's parameters as `R`, when it has `n` of them.
fn params<R: Real>(r: &Record, n: usize) -> Result<Vec<R>, Error> {
    if r.params.len() == n {
        Ok(r.params.iter().map(|&x| R::from_f64(x)).collect())
    } else {
        Err(Error::BadPack)
    }
}

impl Plugin for Kit {
    type Data<R: Real> = KitData<R>;

    fn kinds(&self) -> Kinds {
        Kinds {
            objects: vec![Kind::new("torus", TORUS)],
            maps: vec![Kind::new("marble", MARBLE)],
            shaders: vec![Kind::new("toon", TOON)],
        }
    }

    fn build<R: Real>(&self, records: &Records) -> Result<KitData<R>, Error> {
        let tori = records
            .shapes
            .iter()
            .map(|r| params::<R>(r, 2).map(|p| Torus::new(p[0], p[1])))
            .collect::<Result<_, _>>()?;
        let marbles = records
            .maps
            .iter()
            .map(|r| {
                params::<R>(r, 8).map(|p| Marble {
                    base: Vec3::new(p[0], p[1], p[2]),
                    vein: Vec3::new(p[3], p[4], p[5]),
                    frequency: p[6],
                    turbulence: p[7],
                })
            })
            .collect::<Result<_, _>>()?;
        let toons = records
            .models
            .iter()
            .map(|r| match r.params[..] {
                // A whole number of bands, from 1 to 255.
                [b] if (1.0..=255.0).contains(&b) => Ok(Toon {
                    bands: b.round() as u8,
                }),
                [b] if b < 1.0 => Err(Error::NotPositive),
                [_] => Err(Error::TooLarge),
                _ => Err(Error::BadPack),
            })
            .collect::<Result<_, _>>()?;
        Ok(KitData {
            tori,
            marbles,
            toons,
        })
    }
}

/// The host's loaders with [`Kit`]'s kinds: what `strahl-extended` reads scenes with.
pub fn loaders() -> Loaders<Kit> {
    Loaders::standard().plugin(Kit)
}

/// The `main` of `strahl-extended`. The host's command line and renderer are instantiated
/// for [`Kit`] here, once, and the binary and the tests share that code rather than each
/// compiling it again.
pub fn main() -> std::process::ExitCode {
    strahl_host::cli::main_with(loaders())
}

/// [`strahl_host::render::render_pack_region_with`] with [`Kit`]'s kinds.
pub fn render_pack(
    pack: Vec<u8>,
    opts: &RenderOptions,
    region: Option<Region>,
) -> Result<Rendered, strahl_host::Error> {
    render::render_pack_region_with(pack, opts, region, &|_, _, _| {}, &Kit)
}

impl<R: Real> Extension<R> for KitData<R> {
    // One tracer instead of six in f32, as `Extras`: a shorter build, the same
    // images.
    const SPECIALIZE: bool = false;
    fn shapes(&self) -> usize {
        self.tori.len()
    }
    fn nearest(&self, index: u32, ray: &Ray<R>) -> Option<Candidate<R>> {
        self.extras().nearest(index, ray)
    }
    fn surface<const DETAIL: u8>(
        &self,
        index: u32,
        ray: &Ray<R>,
        c: &Candidate<R>,
    ) -> Option<Hit<R>> {
        self.extras().surface::<DETAIL>(index, ray, c)
    }
    fn bounds(&self, index: u32) -> Option<Aabb<R>> {
        self.extras().bounds(index)
    }
    fn maps(&self) -> usize {
        self.marbles.len()
    }
    fn color(&self, index: u32, ctx: &MapContext<R>) -> Color<R> {
        self.extras().color(index, ctx)
    }
    fn models(&self) -> usize {
        self.toons.len()
    }
    fn shade(&self, index: u16, lighting: &Lighting<R>) -> Color<R> {
        self.extras().shade(index, lighting)
    }
    fn validate(&self) -> Result<(), Error> {
        self.extras().validate()
    }
}
