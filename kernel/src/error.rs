//! The kernel's error type: small, `Copy`, and never a panic.

use core::fmt;

/// Why the kernel refused an input.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Error {
    /// A pixel buffer is smaller than `width * height` pixels.
    BufferTooSmall,
    /// A width or height is zero, or their product overflows.
    BadDimensions,
    /// A tile reaches outside the image.
    TileOutOfBounds,
    /// The frame is neither the whole image nor exactly the tile.
    FrameMismatch,
    /// A value is NaN or infinite.
    NotFinite,
    /// A direction or normal has zero length.
    ZeroVector,
    /// A radius, height, size or intensity that must be positive is not.
    NotPositive,
    /// An index (material, map, mesh, vertex) points past its array.
    IndexOutOfRange,
    /// Caller-provided storage (BVH nodes, order) is too small or inconsistent.
    StorageTooSmall,
    /// Two arrays that must have equal length do not.
    LengthMismatch,
    /// A count exceeds what the kernel's index types hold.
    TooLarge,
    /// A map refers to itself or to a later map, or maps nest too deeply.
    MapCycle,
    /// A transform cannot be inverted.
    SingularTransform,
    /// A field of view outside (0, 180) degrees.
    FieldOfView,
    /// An index of refraction is not positive.
    IndexOfRefraction,
    /// A scene pack is truncated, has trailing bytes, or holds an unknown tag or version.
    BadPack,
    /// The scene needs a feature this build of the kernel leaves out (meshes).
    Unsupported,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let s = match self {
            Error::BufferTooSmall => "pixel buffer is smaller than width * height",
            Error::BadDimensions => "width and height must be positive and their product must fit",
            Error::TileOutOfBounds => "tile reaches outside the image",
            Error::FrameMismatch => "frame must be the whole image or exactly the tile",
            Error::NotFinite => "value is NaN or infinite",
            Error::ZeroVector => "direction or normal has zero length",
            Error::NotPositive => "value must be greater than zero",
            Error::IndexOutOfRange => "index points past the end of its array",
            Error::StorageTooSmall => "caller-provided storage is too small or inconsistent",
            Error::LengthMismatch => "arrays that must have equal length differ",
            Error::TooLarge => "count exceeds what the kernel's indices can hold",
            Error::MapCycle => "map refers to itself, a later map, or nests too deeply",
            Error::SingularTransform => "transform cannot be inverted",
            Error::FieldOfView => "field of view must be inside (0, 180) degrees",
            Error::IndexOfRefraction => "index of refraction must be greater than zero",
            Error::Unsupported => "the scene needs a kernel feature this build leaves out",
            Error::BadPack => {
                "scene pack is malformed (truncated, trailing bytes, unknown tag or version)"
            }
        };
        f.write_str(s)
    }
}

impl core::error::Error for Error {}
