//! Resolving objects: shapes, groups and their transforms, and the meshes they name.

use std::collections::BTreeMap;

use strahl::Affine;
use toml::Spanned;

use super::desc::*;
use super::loaded::*;
use super::resolve::{finite3, is_zero, normalize, Resolver};
use crate::error::Error;
use strahl::pack::Seam;

/// The built-in object types.
const OBJECT_TYPES: [&str; 9] = [
    "plane",
    "sphere",
    "cylinder",
    "cone",
    "ellipsoid",
    "box",
    "disk",
    "mesh",
    "group",
];

impl Resolver<'_> {
    #[allow(clippy::too_many_arguments)]
    pub(super) fn object(
        &self,
        o: &Spanned<ObjectDesc>,
        parent: &Affine,
        materials: &BTreeMap<String, u16>,
        meshes: &BTreeMap<String, usize>,
        out: &mut Vec<Object>,
        depth: usize,
    ) -> Result<(), Error> {
        let span = o.span().start;
        let d = o.get_ref();
        let kind = d.kind.get_ref().as_str();
        let field = |f: &str| format!("objects.{f} (a {kind})");
        if depth > 64 {
            return Err(self.invalid(span, "objects.children", "groups nested at most 64 deep"));
        }
        let local = self.transform(d, span)?;
        let transform = parent.then_after(&local);
        let material = match &d.material {
            None => None,
            Some(m) => Some(
                *materials
                    .get(m.get_ref())
                    .ok_or_else(|| self.unknown(m.span().start, "material", m.get_ref()))?,
            ),
        };
        let custom = self.kinds.object(kind);
        // Fields that belong to other kinds are errors: a typo should not pass silently.
        let allowed: &[&str] = match kind {
            _ if custom.is_some() => &["params"],
            "plane" => &["normal", "distance"],
            "sphere" => &["centre", "radius"],
            "cylinder" => &["radius", "height", "from", "to", "capped"],
            "cone" => &["radius", "top_radius", "height", "from", "to", "capped"],
            "ellipsoid" => &["centre", "radii"],
            "box" => &["min", "max"],
            "disk" => &["centre", "normal", "radius"],
            "mesh" => &["mesh"],
            "group" => &["children"],
            other => {
                let kinds = self.kinds.list(Seam::Shape, &OBJECT_TYPES);
                return Err(self.invalid(
                    d.kind.span().start,
                    "objects.type",
                    &format!("{kinds} (not `{other}`)"),
                ));
            }
        };
        let present = [
            ("centre", d.centre.is_some()),
            ("radius", d.radius.is_some()),
            ("top_radius", d.top_radius.is_some()),
            ("normal", d.normal.is_some()),
            ("distance", d.distance.is_some()),
            ("from", d.from.is_some()),
            ("to", d.to.is_some()),
            ("height", d.height.is_some()),
            ("capped", d.capped.is_some()),
            ("radii", d.radii.is_some()),
            ("min", d.min.is_some()),
            ("max", d.max.is_some()),
            ("mesh", d.mesh.is_some()),
            ("children", d.children.is_some()),
            ("params", d.params.is_some()),
        ];
        if let Some((f, _)) = present.iter().find(|(f, p)| *p && !allowed.contains(f)) {
            return Err(self.invalid(
                span,
                &field(f),
                &format!("only {} for this type", allowed.join(", ")),
            ));
        }
        let positive = |v: Option<&Spanned<f64>>, f: &str| -> Result<f64, Error> {
            match v {
                None => Err(self.missing(span, &field(f), "a number greater than 0")),
                Some(s) => {
                    let x = *s.get_ref();
                    if x.is_finite() && x > 0.0 {
                        Ok(x)
                    } else {
                        Err(self.invalid(s.span().start, &field(f), "a number greater than 0"))
                    }
                }
            }
        };
        let vec3 =
            |v: Option<[f64; 3]>, f: &str, default: Option<[f64; 3]>| -> Result<[f64; 3], Error> {
                match v.or(default) {
                    Some(v) if finite3(&v) => Ok(v),
                    Some(_) => Err(self.invalid(span, &field(f), "finite numbers")),
                    None => Err(self.missing(span, &field(f), "[x, y, z]")),
                }
            };
        let unit = |v: [f64; 3], f: &str| -> Result<[f64; 3], Error> {
            if is_zero(&v) {
                Err(self.invalid(span, &field(f), "a non-zero vector"))
            } else {
                Ok(normalize(v))
            }
        };
        // Planes and disks: the unit normal, +y when not given.
        let normal = || {
            unit(
                vec3(
                    d.normal.as_deref().copied(),
                    "normal",
                    Some([0.0, 1.0, 0.0]),
                )?,
                "normal",
            )
        };
        let mut transform = transform;
        let shape = if let Some(k) = custom {
            Shape::Custom(self.record(
                Seam::Shape,
                k,
                d.params.as_deref(),
                span,
                "objects.params",
            )?)
        } else {
            match kind {
                "group" => {
                    if material.is_some() {
                        return Err(self.invalid(
                            span,
                            &field("material"),
                            "no material on a group (give it to the children)",
                        ));
                    }
                    for c in d.children.iter().flat_map(|c| c.iter()) {
                        self.object(c, &transform, materials, meshes, out, depth + 1)?;
                    }
                    return Ok(());
                }
                "plane" => {
                    let n = normal()?;
                    let distance = d.distance.unwrap_or(0.0);
                    if !distance.is_finite() {
                        return Err(self.invalid(span, &field("distance"), "a finite number"));
                    }
                    Shape::Plane {
                        normal: n,
                        distance,
                    }
                }
                "sphere" => Shape::Sphere {
                    centre: vec3(d.centre, "centre", Some([0.0; 3]))?,
                    radius: positive(d.radius.as_ref(), "radius")?,
                },
                "cylinder" | "cone" => {
                    let radius = positive(d.radius.as_ref(), "radius")?;
                    let capped = d.capped.unwrap_or(true);
                    let height = match (d.from.as_deref().copied(), d.to.as_deref().copied()) {
                        (Some(a), Some(b)) => {
                            // Place the +y shape from `a` to `b`: rotate y onto the axis.
                            let a = vec3(Some(a), "from", None)?;
                            let b = vec3(Some(b), "to", None)?;
                            let axis = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
                            let height =
                                (axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]).sqrt();
                            if height.is_nan() || height <= 0.0 {
                                return Err(self.invalid(
                                    span,
                                    &field("to"),
                                    "a point other than `from`",
                                ));
                            }
                            if d.height.is_some() {
                                return Err(self.invalid(
                                    span,
                                    &field("height"),
                                    "either from/to or height",
                                ));
                            }
                            transform = transform.then_after(&align_y(a, axis));
                            height
                        }
                        (None, None) => positive(d.height.as_deref(), "height")?,
                        _ => {
                            return Err(self.invalid(
                                span,
                                &field("from/to"),
                                "both `from` and `to`",
                            ))
                        }
                    };
                    if kind == "cylinder" {
                        Shape::Cylinder {
                            radius,
                            height,
                            capped,
                        }
                    } else {
                        let top = match d.top_radius.as_deref() {
                            None => 0.0,
                            Some(s) if s.get_ref().is_finite() && *s.get_ref() >= 0.0 => {
                                *s.get_ref()
                            }
                            Some(s) => {
                                return Err(self.invalid(
                                    s.span().start,
                                    &field("top_radius"),
                                    "a number of at least 0",
                                ))
                            }
                        };
                        Shape::Cone {
                            base: radius,
                            top,
                            height,
                            capped,
                        }
                    }
                }
                "ellipsoid" => {
                    let radii = d
                        .radii
                        .as_ref()
                        .ok_or_else(|| self.invalid(span, &field("radii"), "[a, b, c]"))?;
                    let r = *radii.get_ref();
                    if !r.iter().all(|v| v.is_finite() && *v > 0.0) {
                        return Err(self.invalid(
                            radii.span().start,
                            &field("radii"),
                            "three numbers greater than 0",
                        ));
                    }
                    if let Some(c) = d.centre {
                        let c = vec3(Some(c), "centre", None)?;
                        transform = transform.then_after(&Affine::translate(c[0], c[1], c[2]));
                    }
                    Shape::Ellipsoid { radii: r }
                }
                "box" => {
                    let min = vec3(d.min.as_deref().copied(), "min", None)?;
                    let max = vec3(d.max.as_deref().copied(), "max", None)?;
                    if !(0..3).all(|i| min[i] < max[i]) {
                        return Err(self.invalid(
                            span,
                            &field("max"),
                            "a corner above `min` on every axis",
                        ));
                    }
                    Shape::Box { min, max }
                }
                "disk" => Shape::Disk {
                    centre: vec3(d.centre, "centre", Some([0.0; 3]))?,
                    normal: normal()?,
                    radius: positive(d.radius.as_ref(), "radius")?,
                },
                "mesh" => {
                    let m = d.mesh.as_deref().ok_or_else(|| {
                        self.invalid(span, &field("mesh"), "a name from [meshes]")
                    })?;
                    let i = meshes
                        .get(m.get_ref())
                        .ok_or_else(|| self.unknown(m.span().start, "mesh", m.get_ref()))?;
                    Shape::Mesh(*i)
                }
                _ => unreachable!("kinds were checked above"),
            }
        };
        if transform.inverse().is_err() {
            return Err(self.invalid(
                span,
                &field("scale"),
                "a transform that can be inverted (no zero scale)",
            ));
        }
        let material = match (&shape, material) {
            (_, Some(m)) => Some(m),
            (Shape::Mesh(_), None) => None,
            _ => return Err(self.missing(span, &field("material"), "a material name")),
        };
        out.push(Object {
            shape,
            material,
            transform,
            at: span,
        });
        Ok(())
    }

    pub(super) fn transform(&self, d: &ObjectDesc, span: usize) -> Result<Affine, Error> {
        let mut t = Affine::IDENTITY;
        if let Some(&s) = d.scale.as_deref() {
            let s = match s {
                ScaleDesc::Uniform(s) => [s; 3],
                ScaleDesc::Xyz(s) => s,
                ScaleDesc::Uv(_) => {
                    return Err(self.invalid(span, "objects.scale", "a number or [x, y, z]"))
                }
            };
            if !s.iter().all(|v| v.is_finite() && *v != 0.0) {
                return Err(self.invalid(span, "objects.scale", "finite, non-zero numbers"));
            }
            t = Affine::scale(s[0], s[1], s[2]).then_after(&t);
        }
        if let Some(&r) = d.rotate.as_deref() {
            if !finite3(&r) {
                return Err(self.invalid(span, "objects.rotate", "finite degrees"));
            }
            t = Affine::rotate_z(r[2])
                .then_after(&Affine::rotate_y(r[1]))
                .then_after(&Affine::rotate_x(r[0]))
                .then_after(&t);
        }
        if let Some(v) = d.translate {
            if !finite3(&v) {
                return Err(self.invalid(span, "objects.translate", "finite numbers"));
            }
            t = Affine::translate(v[0], v[1], v[2]).then_after(&t);
        }
        Ok(t)
    }
}

/// A rotation (plus translation to `base`) that takes +y to the direction of `axis`.
pub(crate) fn align_y(base: [f64; 3], axis: [f64; 3]) -> Affine {
    let y = normalize(axis);
    // Any vector not parallel to y completes the frame.
    let helper = if y[0].abs() < 0.9 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let cross = |a: [f64; 3], b: [f64; 3]| {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    };
    let x = normalize(cross(y, helper));
    let z = cross(x, y);
    Affine {
        rows: [
            [x[0], y[0], z[0], base[0]],
            [x[1], y[1], z[1], base[1]],
            [x[2], y[2], z[2], base[2]],
        ],
    }
}
