//! Resolving maps (sorted so that each uses only maps before it) and materials.

use std::collections::BTreeMap;

use toml::Spanned;

use super::desc::*;
use super::loaded::*;
use super::resolve::{finite3, Resolver};
use crate::error::Error;
use crate::texture::Textures;
use strahl::map::MAX_MAP_DEPTH;
use strahl::pack::Seam;

/// The built-in map types.
const MAP_TYPES: [&str; 4] = ["solid", "checker", "bitmap", "mix"];

/// The built-in material models (`blinn-phong` is another name for `blinn`).
const MODELS: [&str; 3] = ["lambert", "phong", "blinn"];

impl Resolver<'_> {
    /// Maps in name order; a map may use only maps before it in that order or constants, so
    /// maps referring to later maps are sorted topologically first.
    #[allow(clippy::type_complexity)]
    pub(super) fn maps<'n>(
        &self,
        descs: &'n BTreeMap<String, Spanned<MapDesc>>,
        textures: &mut Textures,
    ) -> Result<(Vec<Map>, BTreeMap<&'n str, u16>, Vec<usize>), Error> {
        // Counts first: nothing below runs on more maps than the kernel takes.
        self.at_most(
            "maps",
            strahl::map::MAX_MAPS,
            descs.iter().map(|(n, d)| (Some(n), d)),
        )?;
        let names: Vec<&String> = descs.keys().collect();
        let position: BTreeMap<&str, usize> = names
            .iter()
            .enumerate()
            .map(|(i, n)| (n.as_str(), i))
            .collect();
        let children = |i: usize| {
            let d = descs[names[i]].get_ref();
            [&d.even, &d.odd, &d.a, &d.b, &d.amount]
        };
        // Resolve in dependency order (the kernel wants children before parents): a
        // depth-first walk with its own stack, so a long chain of maps costs time linear in
        // its length and no call stack.
        let mut order: Vec<usize> = Vec::with_capacity(names.len());
        let mut state = vec![0u8; names.len()];
        let mut stack: Vec<(usize, usize)> = Vec::new();
        for root in 0..names.len() {
            if state[root] != 0 {
                continue;
            }
            state[root] = 1;
            stack.push((root, 0));
            while let Some((i, next)) = stack.last_mut() {
                let i = *i;
                let Some(child) = children(i).get(*next).copied() else {
                    state[i] = 2;
                    order.push(i);
                    stack.pop();
                    continue;
                };
                *next += 1;
                let Some(child) = child else { continue };
                let SlotDesc::Map(name) = child.get_ref() else {
                    continue;
                };
                let j = *position
                    .get(name.as_str())
                    .ok_or_else(|| self.unknown(child.span().start, "map", name))?;
                match state[j] {
                    0 => {
                        state[j] = 1;
                        stack.push((j, 0));
                    }
                    1 => {
                        return Err(self.invalid(
                            child.span().start,
                            &format!("maps.{}", names[i]),
                            "maps that do not refer to themselves in a cycle",
                        ))
                    }
                    _ => {}
                }
            }
        }
        // Constants used by checkers and mixes become solid maps placed before their users.
        let mut maps: Vec<Map> = Vec::new();
        let mut index_of = vec![0u16; names.len()];
        for &i in &order {
            let d = descs[names[i]].get_ref();
            let span = descs[names[i]].span().start;
            let field = |f: &str| format!("maps.{}.{f}", names[i]);
            let slot = |s: &Option<Spanned<SlotDesc>>,
                        f: &str,
                        maps: &mut Vec<Map>|
             -> Result<u16, Error> {
                let Some(s) = s else {
                    return Err(self.invalid(span, &field(f), "a colour or a map name"));
                };
                let c = match s.get_ref() {
                    SlotDesc::Map(name) => {
                        let j = position.get(name.as_str()).copied().unwrap_or(0);
                        return Ok(index_of[j]);
                    }
                    SlotDesc::Color(c) => *c,
                    SlotDesc::Grey(g) => [*g; 3],
                };
                if !finite3(&c) {
                    return Err(self.invalid(s.span().start, &field(f), "finite numbers"));
                }
                maps.push(Map::Solid(c));
                Ok((maps.len() - 1) as u16)
            };
            let kind = d.kind.get_ref().as_str();
            let registered = self.kinds.map(kind);
            // A registered type takes its `params` and nothing a built-in type reads, and a
            // built-in type takes no `params`: a typo should not pass silently.
            let builtin_keys = [
                ("color", d.color.is_some()),
                ("even", d.even.is_some()),
                ("odd", d.odd.is_some()),
                ("scale", d.scale.is_some()),
                ("space", d.space.is_some()),
                ("file", d.file.is_some()),
                ("filter", d.filter.is_some()),
                ("wrap", d.wrap.is_some()),
                ("a", d.a.is_some()),
                ("b", d.b.is_some()),
                ("amount", d.amount.is_some()),
            ];
            if let Some(k) = registered {
                if let Some((key, _)) = builtin_keys.iter().find(|(_, given)| *given) {
                    return Err(self.invalid(
                        span,
                        &field(key),
                        &format!("only `params` for a {}", k.name),
                    ));
                }
            } else if let (Some(p), true) = (&d.params, MAP_TYPES.contains(&kind)) {
                return Err(self.invalid(
                    p.span().start,
                    &field("params"),
                    "no `params` but for a registered map type",
                ));
            }
            let map = match (registered, kind) {
                (Some(k), _) => Map::Custom(self.record(
                    Seam::Map,
                    k,
                    d.params.as_ref(),
                    span,
                    &field("params"),
                )?),
                (None, "solid") => {
                    let c = d
                        .color
                        .ok_or_else(|| self.invalid(span, &field("color"), "[r, g, b]"))?;
                    if !finite3(&c) {
                        return Err(self.invalid(span, &field("color"), "finite numbers"));
                    }
                    Map::Solid(c)
                }
                (None, "checker") => {
                    let even = slot(&d.even, "even", &mut maps)?;
                    let odd = slot(&d.odd, "odd", &mut maps)?;
                    let scale = match d.scale {
                        None => 1.0,
                        Some(ScaleDesc::Uniform(s)) => s,
                        Some(_) => {
                            return Err(self.invalid(
                                span,
                                &field("scale"),
                                "one number of cells per unit",
                            ))
                        }
                    };
                    if !(scale.is_finite() && scale > 0.0) {
                        return Err(self.invalid(span, &field("scale"), "a number greater than 0"));
                    }
                    let uv = match d.space.as_ref().map(|s| s.get_ref().as_str()) {
                        None | Some("solid") => false,
                        Some("uv") => true,
                        Some(_) => {
                            return Err(self.invalid(span, &field("space"), "`solid` or `uv`"))
                        }
                    };
                    Map::Checker {
                        even,
                        odd,
                        scale,
                        uv,
                    }
                }
                (None, "bitmap") => {
                    let file = d
                        .file
                        .as_ref()
                        .ok_or_else(|| self.invalid(span, &field("file"), "an image file"))?;
                    let texture = textures
                        .load(&self.dir.join(file.get_ref()))
                        .map_err(|e| e.with_location(self.at(file.span().start)))?;
                    let scale = match d.scale {
                        None => [1.0, 1.0],
                        Some(ScaleDesc::Uniform(s)) => [s, s],
                        Some(ScaleDesc::Uv(s)) => s,
                        Some(ScaleDesc::Xyz(_)) => {
                            return Err(self.invalid(span, &field("scale"), "a number or [u, v]"))
                        }
                    };
                    if !(scale[0].is_finite() && scale[1].is_finite()) {
                        return Err(self.invalid(span, &field("scale"), "finite numbers"));
                    }
                    let bilinear = match d.filter.as_ref().map(|s| s.get_ref().as_str()) {
                        None | Some("bilinear") => true,
                        Some("nearest") => false,
                        Some(_) => {
                            return Err(self.invalid(
                                span,
                                &field("filter"),
                                "`nearest` or `bilinear`",
                            ))
                        }
                    };
                    let clamp = match d.wrap.as_ref().map(|s| s.get_ref().as_str()) {
                        None | Some("repeat") => false,
                        Some("clamp") => true,
                        Some(_) => {
                            return Err(self.invalid(span, &field("wrap"), "`repeat` or `clamp`"))
                        }
                    };
                    Map::Bitmap {
                        texture,
                        scale,
                        bilinear,
                        clamp,
                    }
                }
                (None, "mix") => Map::Mix {
                    a: slot(&d.a, "a", &mut maps)?,
                    b: slot(&d.b, "b", &mut maps)?,
                    amount: slot(&d.amount, "amount", &mut maps)?,
                },
                (None, other) => {
                    let kinds = self.kinds.list(Seam::Map, &MAP_TYPES);
                    return Err(self.invalid(
                        d.kind.span().start,
                        &field("type"),
                        &format!("{kinds} (not `{other}`)"),
                    ));
                }
            };
            maps.push(map);
            index_of[i] = (maps.len() - 1) as u16;
            if maps.len() > strahl::map::MAX_MAPS {
                return Err(self.invalid(
                    span,
                    &format!("maps.{}", names[i]),
                    &format!(
                        "at most {} maps, the constants of checkers and mixes included",
                        strahl::map::MAX_MAPS
                    ),
                ));
            }
        }
        // Nesting as the kernel counts it, refused at the first map (in name order) too deep.
        let depths = depths(&maps);
        if let Some(i) = (0..names.len()).find(|&i| depths[index_of[i] as usize] > MAX_MAP_DEPTH) {
            return Err(self.invalid(
                descs[names[i]].span().start,
                &format!("maps.{}", names[i]),
                &format!("maps nested at most {MAX_MAP_DEPTH} deep"),
            ));
        }
        let named = names
            .iter()
            .zip(&index_of)
            .map(|(n, &i)| (n.as_str(), i))
            .collect();
        Ok((maps, named, depths))
    }

    pub(super) fn material(
        &self,
        name: &str,
        m: &Spanned<MaterialDesc>,
        map_index: &BTreeMap<&str, u16>,
        maps: &mut Vec<Map>,
        depths: &[usize],
    ) -> Result<Material, Error> {
        let span = m.span().start;
        let d = m.get_ref();
        let field = |f: &str| format!("materials.{name}.{f}");
        let slot = |s: &Option<Spanned<SlotDesc>>, f: &str, default: Slot| -> Result<Slot, Error> {
            let Some(s) = s else {
                return Ok(default);
            };
            let c = match s.get_ref() {
                SlotDesc::Map(n) => {
                    return map_index
                        .get(n.as_str())
                        .map(|&i| Slot::Map(i))
                        .ok_or_else(|| self.unknown(s.span().start, "map", n));
                }
                SlotDesc::Color(c) => *c,
                SlotDesc::Grey(g) => [*g; 3],
            };
            if !finite3(&c) {
                return Err(self.invalid(s.span().start, &field(f), "finite numbers"));
            }
            Ok(Slot::Color(c))
        };
        let coef = |s: &Option<SlotDesc>, f: &str| -> Result<[f64; 3], Error> {
            let c = match s {
                None => [0.0; 3],
                Some(SlotDesc::Grey(g)) => [*g; 3],
                Some(SlotDesc::Color(c)) => *c,
                Some(SlotDesc::Map(_)) => {
                    return Err(self.invalid(span, &field(f), "a number or [r, g, b]"))
                }
            };
            if !finite3(&c) || c.iter().any(|v| *v < 0.0) {
                return Err(self.invalid(span, &field(f), "finite numbers of at least 0"));
            }
            Ok(c)
        };
        let name_of_model = d.model.as_ref().map(|s| s.get_ref().as_str());
        let registered = name_of_model.and_then(|m| self.kinds.shader(m));
        let built_in = name_of_model.is_none_or(|m| m == "blinn-phong" || MODELS.contains(&m));
        if let (true, Some(p)) = (built_in, &d.params) {
            return Err(self.invalid(
                p.span().start,
                &field("params"),
                "no `params` but for a registered model",
            ));
        }
        let model = match (registered, name_of_model) {
            (Some(k), _) => {
                let i = self.record(Seam::Model, k, d.params.as_ref(), span, &field("params"))?;
                let i = u16::try_from(i).map_err(|_| {
                    self.invalid(span, &field("model"), "at most 65 535 registered models")
                })?;
                strahl::Model::Custom(i)
            }
            (None, None | Some("phong")) => strahl::Model::Phong,
            (None, Some("lambert")) => strahl::Model::Lambert,
            (None, Some("blinn") | Some("blinn-phong")) => strahl::Model::BlinnPhong,
            (None, Some(other)) => {
                let kinds = self.kinds.list(Seam::Model, &MODELS);
                return Err(self.invalid(
                    d.model.as_ref().map_or(span, |s| s.span().start),
                    &field("model"),
                    &format!("{kinds} (not `{other}`)"),
                ));
            }
        };
        let diffuse = slot(&d.diffuse, "diffuse", Slot::Color([0.8; 3]))?;
        let ior = match &d.ior {
            None => 1.0,
            Some(v) => {
                let v = *v.get_ref();
                if !(v.is_finite() && v > 0.0) {
                    return Err(self.invalid(
                        d.ior.as_ref().map_or(span, |s| s.span().start),
                        &field("ior"),
                        "a number greater than 0",
                    ));
                }
                v
            }
        };
        let shininess = d.shininess.unwrap_or(32.0);
        if !(shininess.is_finite() && (0.0..=10_000.0).contains(&shininess)) {
            return Err(self.invalid(span, &field("shininess"), "a number from 0 to 10000"));
        }
        let bump = match &d.bump {
            None => None,
            Some(b) => {
                let i = map_index
                    .get(b.get_ref().as_str())
                    .ok_or_else(|| self.unknown(b.span().start, "map", b.get_ref()))?;
                let s = d.bump_strength.unwrap_or(1.0);
                if !s.is_finite() {
                    return Err(self.invalid(span, &field("bump_strength"), "a finite number"));
                }
                Some((*i, s))
            }
        };
        Ok(Material {
            name: name.to_string(),
            model,
            ambient: match d.ambient {
                Some(_) => slot(&d.ambient, "ambient", diffuse)?,
                None => {
                    // The default ambient mixes the diffuse map one level further down.
                    let nested = match diffuse {
                        Slot::Map(i) => depths.get(i as usize).copied().unwrap_or(0),
                        Slot::Color(_) => 0,
                    };
                    if nested >= MAX_MAP_DEPTH {
                        return Err(self.missing(
                            d.diffuse.as_ref().map_or(span, |s| s.span().start),
                            &field("ambient"),
                            "an ambient slot of its own: the default one mixes the diffuse map \
                             one level deeper than the kernel's limit of 16",
                        ));
                    }
                    default_ambient(diffuse, maps)
                }
            },
            diffuse,
            specular: slot(&d.specular, "specular", Slot::Color([0.0; 3]))?,
            emissive: slot(&d.emissive, "emissive", Slot::Color([0.0; 3]))?,
            shininess,
            reflection: coef(&d.reflection, "reflection")?,
            transmission: coef(&d.transmission, "transmission")?,
            ior,
            fresnel: d.fresnel,
            bump,
        })
    }
}
